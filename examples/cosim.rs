fn main() {
    let s = rehabsim::scenario::Scenario::load(std::path::Path::new("scenarios/cable_leg_passive.toml"), &["scenario.duration_s=5".into()]).unwrap();
    let p = rehabsim::robots::prepare(&s).unwrap();
    let _ = p.simulate(false).unwrap();
}
