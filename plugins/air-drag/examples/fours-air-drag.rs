//! The `fours` command line with the air-drag element: rig scenes may add
//! `[elements.air_drag]` with keys `plate` and `shaft`.
//!
//! cargo run --release -p air-drag --example fours-air-drag -- run scenes/rig/fig-4.20-harmonic.toml --set elements.air_drag.plate=1e-3

fn main() -> std::process::ExitCode {
    fours::main(fours::Plugins::builtin().with_element(air_drag::AirDragPlugin))
}
