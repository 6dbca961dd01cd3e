//! The `fours` command line with the deadband law added: every subcommand, every engine.
//!
//! cargo run --release -p deadband-law --example fours-deadband -- run plugins/deadband-law/scenes/fig-4.18-step-deadband.toml

fn main() -> std::process::ExitCode {
    fours::main(fours::Plugins::builtin().with_law(deadband_law::DeadbandPlugin))
}
