//! What every module of the suite runs the CLI with.

use std::process::{Command, Output};

/// Runs the CLI from the repository root; runs record nothing unless a test asks.
pub fn fours(args: &[&str]) -> Output {
    let mut args = args.to_vec();
    if args.first() == Some(&"run")
        && !["--out", "--plot", "--no-record"]
            .iter()
            .any(|a| args.contains(a))
    {
        args.push("--no-record");
    }
    Command::new(env!("CARGO_BIN_EXE_fours"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("the binary runs")
}

/// Standard output and error, for a failed assertion's message.
pub fn text(o: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Starts the CLI from the repository root with its output piped, for a test that signals it.
pub fn spawn(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_fours"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

/// Ctrl-C, as a terminal sends it: SIGINT to `child`.
pub fn ctrl_c(child: &std::process::Child) {
    assert!(Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap()
        .success());
}
