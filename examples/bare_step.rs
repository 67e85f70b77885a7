fn main() {
    let model = rehabsim::model::urdf::load_file(std::path::Path::new("urdf/cable_leg.urdf")).unwrap();
    let mut w = rehabsim::physics::World::new(&model, &Default::default()).unwrap();
    for _ in 0..5000 { w.step(); }
}
