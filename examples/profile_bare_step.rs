//! Profiling aid: 5000 bare rapier steps of the cable leg's world (no controller, no loads).
//! `valgrind --tool=callgrind ./target/release/examples/profile_bare_step` counts instructions
//! (repeatable on a noisy machine); compare with `profile_cosim`.

use std::path::Path;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let model = rehabsim::model::urdf::load_file(Path::new("urdf/cable_leg.urdf"))?;
    let mut world = rehabsim::physics::World::new(&model, &Default::default())?;
    for _ in 0..5000 {
        world.step();
    }
    Ok(())
}
