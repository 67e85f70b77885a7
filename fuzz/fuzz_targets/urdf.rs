//! Any text as a URDF: the planar loader and building the rapier world from what it accepts
//! must return a value or an error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(model) = rehabsim::model::urdf::load_str(text, "fuzz.urdf") {
        if let Ok(mut world) = rehabsim::physics::World::new(&model, &Default::default()) {
            world.step();
        }
    }
});
