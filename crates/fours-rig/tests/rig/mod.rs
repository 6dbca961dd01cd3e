mod acceptance;
mod base;
mod clutch;
mod convergence;
mod decay;
mod energy;
mod ideal;
mod identification;
mod step;

use fours_model::SwitchingLaw;
use fours_rig::{run_rig, RigBooks, RigConfig, RigEvent, RigSample};

/// Runs a scene and collects samples and events.
pub fn run(
    cfg: RigConfig,
    law: Box<dyn SwitchingLaw>,
) -> (Vec<RigSample>, Vec<RigEvent>, RigBooks) {
    let (mut s, mut e) = (vec![], vec![]);
    let books = run_rig(cfg, law, |x| s.push(x.clone()), |x| e.push(x.clone())).expect("run");
    (s, e, books)
}
