//! Input files: only regular files of bounded size are read.
#![allow(clippy::unwrap_used)]

use uvbot_core::read_regular_file;

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("uvbot-core-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn only_regular_files_within_the_cap_are_read() {
    let d = scratch("files");
    let f = d.join("a.txt");
    std::fs::write(&f, b"0123456789").unwrap();
    assert_eq!(read_regular_file(&f, 10).unwrap(), b"0123456789");
    let e = read_regular_file(&f, 9).unwrap_err().to_string();
    assert!(e.contains("is 10 bytes; expected at most 9"), "{e}");
    // a folder, a device, a FIFO: refused before any read (a FIFO with no
    // writer would block the read forever)
    let e = read_regular_file(&d, 1 << 20).unwrap_err().to_string();
    assert!(e.contains("not a regular file"), "{e}");
    if std::path::Path::new("/dev/zero").exists() {
        let e = read_regular_file(std::path::Path::new("/dev/zero"), 1 << 20)
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    let fifo = d.join("fifo");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success());
    if made {
        let e = read_regular_file(&fifo, 1 << 20).unwrap_err().to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }
    // missing: the system's error
    assert!(read_regular_file(&d.join("none"), 10).is_err());
    std::fs::remove_dir_all(&d).ok();
}
