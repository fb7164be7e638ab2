//! Progress on stderr (indicatif bars on a terminal, plain lines
//! otherwise), the log level, and a quiet end on a broken pipe.

use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressStyle};
use uvbot_plan::Progress;

/// Progress of the long stages on stderr: indicatif bars on a terminal,
/// plain lines otherwise, nothing with `quiet`.
pub(crate) struct Bars {
    bar: Mutex<Option<ProgressBar>>,
    quiet: bool,
}

impl Bars {
    pub(crate) fn new(quiet: bool) -> Self {
        Self {
            bar: Mutex::new(None),
            quiet,
        }
    }
}

/// When stderr is not a terminal (a log, CI), a stage is a plain line when
/// it begins and one when it ends, with its time.
struct PlainStage {
    name: String,
    total: u64,
    done: u64,
    started: std::time::Instant,
    last_line: std::time::Instant,
}

/// A long stage off a terminal prints how far it got this often, s.
const PLAIN_EVERY_S: f64 = 10.0;

/// `12/40 steps` against a known total, `12 steps` otherwise.
fn steps(done: u64, total: u64) -> String {
    if total > 0 {
        format!("{done}/{total} steps")
    } else {
        format!("{done} steps")
    }
}

static PLAIN: Mutex<Option<PlainStage>> = Mutex::new(None);

fn stderr_is_terminal() -> bool {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal()
}

impl Progress for Bars {
    fn stage(&self, name: &str, total: u64) {
        if self.quiet {
            return;
        }
        if !stderr_is_terminal() {
            if total > 0 {
                eprintln!("{name}: {total} steps …");
            } else {
                eprintln!("{name} …");
            }
            if let Ok(mut p) = PLAIN.lock() {
                let now = std::time::Instant::now();
                *p = Some(PlainStage {
                    name: name.to_string(),
                    total,
                    done: 0,
                    started: now,
                    last_line: now,
                });
            }
            return;
        }
        // a known total is a bar; an unknown one (LP iterations) a spinner
        let (bar, template) = if total > 0 {
            (
                ProgressBar::new(total),
                "{msg:>28} [{bar:30}] {pos}/{len} {elapsed}",
            )
        } else {
            (
                ProgressBar::new_spinner(),
                "{msg:>28} {spinner} {pos} {elapsed}",
            )
        };
        let bar = bar.with_message(name.to_string());
        if total == 0 {
            bar.enable_steady_tick(std::time::Duration::from_millis(200));
        }
        bar.set_style(
            ProgressStyle::with_template(template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        if let Ok(mut b) = self.bar.lock() {
            *b = Some(bar);
        }
    }
    fn inc(&self, n: u64) {
        if let Ok(b) = self.bar.lock() {
            if let Some(b) = b.as_ref() {
                b.inc(n);
            }
        }
        if let Some(p) = PLAIN.lock().ok().as_mut().and_then(|p| p.as_mut()) {
            p.done += n;
            if p.last_line.elapsed().as_secs_f64() >= PLAIN_EVERY_S {
                p.last_line = std::time::Instant::now();
                eprintln!(
                    "{}: {} so far, {:.0} s",
                    p.name,
                    steps(p.done, p.total),
                    p.started.elapsed().as_secs_f64()
                );
            }
        }
    }
    fn finish(&self) {
        if let Ok(mut b) = self.bar.lock() {
            if let Some(b) = b.take() {
                b.finish_and_clear();
            }
        }
        if let Some(p) = PLAIN.lock().ok().and_then(|mut p| p.take()) {
            eprintln!(
                "{}: {} done in {:.1} s",
                p.name,
                steps(p.done.max(p.total), p.total),
                p.started.elapsed().as_secs_f64()
            );
        }
    }
}

/// Log lines (the reach map built or loaded, and where) on stderr: `info`
/// by default, `warn` with `-q`, `debug` with `--verbose`;
/// `RUST_LOG=trace|debug|info|warn|error|off` overrides them.
pub(crate) fn init_logging(verbose: bool) {
    // args_os: an argument that is not UTF-8 (a path) must not panic here
    let quiet = std::env::args_os().any(|a| a == "-q" || a == "--quiet");
    let default = if verbose {
        "debug"
    } else if quiet {
        "warn"
    } else {
        "info"
    };
    let wanted = std::env::var("RUST_LOG").unwrap_or_else(|_| default.to_string());
    let level = match wanted.to_lowercase().as_str() {
        "off" => return,
        "error" => tracing::Level::ERROR,
        "warn" => tracing::Level::WARN,
        "debug" => tracing::Level::DEBUG,
        "trace" => tracing::Level::TRACE,
        _ => tracing::Level::INFO,
    };
    let _ = tracing_subscriber::fmt()
        .with_max_level(level)
        .with_writer(std::io::stderr)
        .with_target(false)
        .without_time()
        .with_ansi(stderr_is_terminal())
        .try_init();
}

/// Output piped into a reader that stops early (`uvbot compare … | head`)
/// ends the program quietly, as SIGPIPE ends C tools (status 141), instead
/// of `println!`'s panic.
pub(crate) fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.contains("Broken pipe") {
            std::process::exit(141);
        }
        default(info)
    }));
}
