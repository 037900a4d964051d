//! Embeds the source revision the binary is built from (`git rev-parse HEAD`, `-dirty` when
//! tracked files differ from it), so a report names the code that made it, not whatever the
//! working tree holds when it runs. "unknown" outside a repository (a source tarball).

fn main() {
    let run = |args: &[&str]| {
        std::process::Command::new("git")
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let rev = match run(&["rev-parse", "HEAD"]) {
        Some(r) => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"])
                .is_some_and(|s| !s.is_empty());
            if dirty {
                format!("{r}-dirty")
            } else {
                r
            }
        }
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=SKELFIX_GIT_REVISION={rev}");
    for p in [
        "../../.git/HEAD",
        "../../.git/index",
        "src",
        "../skelfix/src",
    ] {
        println!("cargo:rerun-if-changed={p}");
    }
}
