//! The `fours` command line with the hardening-springs engine: lumped scenes may add
//! `[engine] kind = "hardening_springs"` with keys beta1, beta2 and substeps.
//!
//! cargo run --release -p hardening-springs --example fours-hardening -- run plugins/hardening-springs/scenes/table-2.3-hardening.toml

fn main() -> std::process::ExitCode {
    fours::main(fours::Plugins::builtin().with_engine(hardening_springs::HardeningPlugin))
}
