//! `fours`: the command line with the built-in laws.

fn main() -> std::process::ExitCode {
    fours::cli::main(fours::laws::Laws::builtin())
}
