//! The one integration-test binary of the CLI crate.

mod suite {
    mod cli;
    mod record;
    mod solve;
    mod sweep;
}
