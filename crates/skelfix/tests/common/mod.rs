//! Helpers shared by the format tests.
#![allow(dead_code)]

use skelfix::Vec3;
use std::path::PathBuf;

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skelfix-formats-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

pub fn data(rel: &str) -> PathBuf {
    let p = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../../shared/data")).join(rel);
    assert!(
        p.exists(),
        "{} not found: these tests need the real data in ../shared/data",
        p.display()
    );
    p
}

pub fn close(a: Vec3, b: Vec3, tol: f64) -> bool {
    (a - b).norm() <= tol
}

/// Every prefix and a few byte flips of `text` must give Ok or Err, never a panic.
pub fn no_panic(text: &str, parse: impl Fn(&str)) {
    let b = text.as_bytes();
    for cut in (0..b.len()).step_by((b.len() / 60).max(1)) {
        if let Ok(s) = std::str::from_utf8(&b[..cut]) {
            parse(s);
        }
    }
    for (k, rep) in [b'9', b';', b'\t', b'-', b'e', b'{', b'"', b'\n']
        .iter()
        .enumerate()
    {
        let mut m = b.to_vec();
        let at = (k * 7919 + 13) % m.len().max(1);
        if !m.is_empty() {
            m[at] = *rep;
        }
        if let Ok(s) = std::str::from_utf8(&m) {
            parse(s);
        }
    }
}
