//! The one integration-test binary of the CLI crate.

mod suite {
    mod abuse;
    mod cli;
    mod cluster;
    mod common;
    mod measured;
    mod record;
    mod report;
    mod rig;
    mod solve;
    mod sweep;
    mod tables;
}
