//! Name patterns of a room mesh's shell and part rules.

/// `*` any run, `?` one character; ASCII case ignored. Linear in the
/// name for each star (the greedy two-pointer match: on a mismatch only the
/// last star takes one more character), so no pattern backtracks
/// exponentially.
pub fn name_matches(pattern: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pattern.chars().collect(), name.chars().collect());
    let same = |a: char, b: char| a == '?' || a.eq_ignore_ascii_case(&b);
    let (mut i, mut j) = (0, 0);
    // the last star's position in the pattern, and where in the name its run ends
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        if i < p.len() && p[i] == '*' {
            star = Some((i, j));
            i += 1;
        } else if i < p.len() && same(p[i], n[j]) {
            i += 1;
            j += 1;
        } else if let Some((si, sj)) = star {
            // the star takes one more character
            star = Some((si, sj + 1));
            i = si + 1;
            j = sj + 1;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|&c| c == '*')
}
