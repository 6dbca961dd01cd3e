//! The one integration-test binary of the CLI crate.

mod suite {
    mod abuse;
    mod cli;
    mod common;
    mod record;
    mod solve;
    mod sweep;
}
