//! The `fours` command line that also writes `<scene>.signals.csv` beside the `.rrd` and
//! `.mcap` of every run.
//!
//! cargo run --release -p signals-csv --example fours-signals-csv -- run scenes/rig/fig-4.20-harmonic.toml

fn main() -> std::process::ExitCode {
    fours::main(fours::Plugins::builtin().with_recorder(signals_csv::SignalsCsv))
}
