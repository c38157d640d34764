//! A scene the defaults were not tuned on: the Duplex_A level 1 with other obstacles,
//! another person, faults of other sizes and directions, another seed
//! (`launch_configs/params/sim_base_duplex.yaml`). Same Done-when figures.

mod common;

#[test]
fn held_out_duplex_drive_meets_the_figures() {
    let scn = common::scenario("sim_base_duplex.yaml");
    let (sim, ticks) = common::drive_checked(&scn);
    let r = common::replay_and_evaluate(&scn, &sim, &ticks);
    common::assert_done_when("duplex seed 23", &r, 0.95);
}
