//! The room-preparation section: what staff move before the round, where,
//! and what it unlocks (`uvbot_mission::prepare`).

use std::fmt::Write as _;

use crate::escape;

/// The room-preparation section: what to move, where, and what it unlocks.
pub(crate) fn section(p: &uvbot_mission::Preparation, made: bool) -> String {
    let mut h = String::from("<section id=\"preparation\"><h2>Room preparation</h2>\n");
    if p.moves.is_empty() {
        let _ = writeln!(
            h,
            "<p>No move of movable furniture (chairs, over-bed tables, carts, bins, IV poles, bedside cabinets) lets the arm reach more of the {:.2} m² of hotspot surface it cannot reach.</p></section>",
            p.blocked_m2
        );
        return h;
    }
    let _ = writeln!(
        h,
        "<p>{} The arm cannot reach {:.2} m² of hotspot surface as the room is; {:.2} m² once these moves are made.</p>",
        if made {
            "These moves were made before planning (<code>--prepare</code>)."
        } else {
            "Before the round, move: (plan with <code>--prepare</code> to plan the room so.)"
        },
        p.blocked_m2,
        p.blocked_prepared_m2
    );
    h.push_str("<table><tr><th>piece</th><th>move</th><th>hotspot surface then reached</th><th>cards</th></tr>\n");
    for m in &p.moves {
        let d = m.shift_m[0].hypot(m.shift_m[1]);
        let _ = writeln!(
            h,
            "<tr><td class=\"words\">{}</td><td class=\"words\">{d:.1} m {}, {}</td><td>{:.2} m²</td><td class=\"words\">{}</td></tr>",
            escape(&m.piece),
            escape(&m.direction),
            escape(&m.to),
            m.unlocks_hotspot_m2,
            escape(&m.cards.join(", "))
        );
    }
    h.push_str("</table></section>\n");
    h
}
