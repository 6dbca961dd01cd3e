//! `fours`: the command line with the built-in laws and recordings.

fn main() -> std::process::ExitCode {
    fours::main(fours::Plugins::builtin())
}
