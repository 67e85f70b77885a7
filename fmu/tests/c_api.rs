//! The FMU's C functions driven directly, as an importing tool calls them: bad input from the
//! importer is an error status and a message naming the variable or the call, never a crash;
//! two instances in one process share nothing.

use rehabsim::fmi::export::{contents, Request};
use rehabsim::fmi::Mode;
use rehabsim_fmu::*;
use std::ffi::{c_uint, CString};
use std::path::{Path, PathBuf};

const OK: i32 = 0;
const ERROR: i32 = 3;

/// The FMU's files unpacked into a temporary folder; returns it, the GUID and the layout.
fn unpacked(scenario: &str, mode: Mode) -> (tempfile::TempDir, String, rehabsim::fmi::Layout) {
    unpacked_with(scenario, &[], mode)
}

/// The same, exported with `--set` overrides.
fn unpacked_with(
    scenario: &str,
    overrides: &[&str],
    mode: Mode,
) -> (tempfile::TempDir, String, rehabsim::fmi::Layout) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = root.join("scenarios").join(scenario);
    let req = Request {
        scenario: scenario.clone(),
        overrides: overrides.iter().map(|o| o.to_string()).collect(),
        out: PathBuf::from("unused.fmu"),
        mode,
        // The binary is not loaded here: the test calls the functions linked into it.
        library: Some(scenario),
    };
    let (layout, files) = contents(&req).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes) in &files {
        let p = dir.path().join(name);
        std::fs::create_dir_all(p.parent().unwrap()).unwrap();
        std::fs::write(p, bytes).unwrap();
    }
    let md = std::fs::read_to_string(dir.path().join("modelDescription.xml")).unwrap();
    let guid = md
        .split("guid=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .to_string();
    (dir, guid, layout)
}

fn uri(dir: &Path) -> CString {
    CString::new(format!("file://{}/resources", dir.display())).unwrap()
}

fn instantiate(dir: &Path, guid: &str) -> Fmi2Component {
    let (name, guid, uri) = (
        CString::new("test").unwrap(),
        CString::new(guid).unwrap(),
        uri(dir),
    );
    unsafe {
        fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    }
}

fn start(c: Fmi2Component, stop: f64) {
    unsafe {
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK, "{:?}", last_message());
    }
}

fn set(c: Fmi2Component, vr: &[c_uint], v: &[f64]) -> i32 {
    unsafe { fmi2SetReal(c, vr.as_ptr(), vr.len(), v.as_ptr()) }
}

fn get(c: Fmi2Component, vr: &[c_uint]) -> Vec<f64> {
    let mut v = vec![0.0; vr.len()];
    assert_eq!(
        unsafe { fmi2GetReal(c, vr.as_ptr(), vr.len(), v.as_mut_ptr()) },
        OK
    );
    v
}

fn message() -> String {
    last_message().unwrap_or_default()
}

#[test]
fn bad_input_from_the_importer_is_an_error_status_naming_it() {
    let (dir, guid, layout) = unpacked("cable_leg_passive.toml", Mode::External);
    let c = instantiate(dir.path(), &guid);
    assert!(!c.is_null(), "{}", message());
    unsafe {
        // doStep before enterInitializationMode.
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 1), ERROR);
        assert!(
            message().contains("before fmi2EnterInitializationMode"),
            "{}",
            message()
        );
        // An unknown value reference.
        assert_eq!(set(c, &[9999], &[1.0]), ERROR);
        assert!(
            message().contains("unknown value reference 9999"),
            "{}",
            message()
        );
        let mut x = [0.0];
        assert_eq!(fmi2GetReal(c, [4242].as_ptr(), 1, x.as_mut_ptr()), ERROR);
        assert!(message().contains("4242"), "{}", message());
        // A NaN input, named.
        let cable1 = layout
            .reals
            .iter()
            .position(|v| v.signal.name == "cable1.tension")
            .unwrap() as c_uint;
        assert_eq!(set(c, &[cable1], &[f64::NAN]), ERROR);
        assert!(
            message().contains("'cable1.tension'") && message().contains("NaN"),
            "{}",
            message()
        );
        // An output cannot be set.
        let out = layout
            .reals
            .iter()
            .position(|v| v.signal.name == "truth.hip.q")
            .unwrap() as c_uint;
        assert_eq!(set(c, &[out], &[0.0]), ERROR);
        assert!(message().contains("'truth.hip.q'"), "{}", message());
        start(c, 2.5);
        // A negative step, a zero step, and one that is not a whole number of control periods.
        for h in [-0.01, 0.0, 0.015, f64::NAN] {
            assert_eq!(fmi2DoStep(c, 0.0, h, 1), ERROR, "h = {h}");
            assert!(message().contains("communicationStepSize"), "{}", message());
        }
        // The wrong communication point.
        assert_eq!(fmi2DoStep(c, 0.5, 0.01, 1), ERROR);
        assert!(
            message().contains("currentCommunicationPoint"),
            "{}",
            message()
        );
        // A parameter after initialisation.
        let p = layout
            .reals
            .iter()
            .position(|v| v.signal.name == "sensors.angle_noise_rad")
            .unwrap() as c_uint;
        assert_eq!(set(c, &[p], &[0.1]), ERROR);
        assert!(
            message().contains("'sensors.angle_noise_rad'"),
            "{}",
            message()
        );
        // After all that the instance still steps.
        assert_eq!(fmi2DoStep(c, 0.0, 0.01, 1), OK, "{}", message());
        // Stepping past the stop time is an error saying where the run ended.
        assert_eq!(fmi2DoStep(c, 0.01, 5.0, 1), ERROR);
        assert!(message().contains("the run ended"), "{}", message());
        assert_eq!(fmi2Terminate(c), OK);
        fmi2FreeInstance(c);
        // A NULL component.
        assert_eq!(fmi2DoStep(std::ptr::null_mut(), 0.0, 0.01, 1), ERROR);
    }
}

#[test]
fn a_missing_resource_or_a_foreign_guid_fails_instantiation_with_a_message() {
    let (dir, guid, _) = unpacked("cable_leg_passive.toml", Mode::External);
    assert!(instantiate(dir.path(), "{not-this-one}").is_null());
    assert!(message().contains("GUID"), "{}", message());
    std::fs::remove_file(dir.path().join("resources/urdf/cable_leg.urdf")).unwrap();
    assert!(instantiate(dir.path(), &guid).is_null());
    assert!(message().contains("cable_leg.urdf"), "{}", message());
    std::fs::remove_file(
        dir.path()
            .join("resources/scenarios/cable_leg_passive.toml"),
    )
    .unwrap();
    assert!(instantiate(dir.path(), &guid).is_null());
    assert!(message().contains("missing resource"), "{}", message());
    assert!(instantiate(Path::new("/nonexistent"), &guid).is_null());
    assert!(
        message().contains("missing resource") && message().contains("fmu.toml"),
        "{}",
        message()
    );
}

/// Steps `c` for `n` control periods with tensions `f` on every step; returns the truth
/// outputs after every step.
fn drive(c: Fmi2Component, layout: &rehabsim::fmi::Layout, f: [f64; 4], k: usize) -> Vec<f64> {
    let inputs: Vec<c_uint> = (0..4).collect();
    let truth: Vec<c_uint> = layout
        .refs(rehabsim::fmi::Causality::Truth)
        .iter()
        .map(|&i| i as c_uint)
        .collect();
    assert_eq!(set(c, &inputs, &f), OK);
    let t = k as f64 * layout.period_s;
    assert_eq!(
        unsafe { fmi2DoStep(c, t, layout.period_s, 1) },
        OK,
        "{}",
        message()
    );
    get(c, &truth)
}

#[test]
fn two_instances_in_one_process_share_nothing() {
    let (dir, guid, layout) = unpacked("cable_leg_passive.toml", Mode::External);
    let (a, b) = (
        instantiate(dir.path(), &guid),
        instantiate(dir.path(), &guid),
    );
    start(a, 2.5);
    start(b, 2.5);
    let (fa, fb) = ([0.1, 5.0, 0.1, 5.0], [20.0, 0.1, 20.0, 0.1]);
    let mut ta = Vec::new();
    let mut tb = Vec::new();
    for k in 0..50 {
        ta.push(drive(a, &layout, fa, k));
        tb.push(drive(b, &layout, fb, k));
    }
    // The same inputs alone in a fresh instance give the same run, bit for bit.
    let solo = instantiate(dir.path(), &guid);
    start(solo, 2.5);
    let ts: Vec<Vec<f64>> = (0..50).map(|k| drive(solo, &layout, fa, k)).collect();
    assert_eq!(ta, ts);
    // And the other instance really ran something else: its hip went the other way.
    assert!(
        ta[49][0] * tb[49][0] < 0.0,
        "hip a {} b {}",
        ta[49][0],
        tb[49][0]
    );
    for c in [a, b, solo] {
        unsafe {
            assert_eq!(fmi2Terminate(c), OK);
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn controller_inside_has_no_inputs_and_steps_many_periods_at_once() {
    let (dir, guid, layout) = unpacked("cable_leg_passive.toml", Mode::Inside);
    assert!(layout.refs(rehabsim::fmi::Causality::Input).is_empty());
    let c = instantiate(dir.path(), &guid);
    start(c, 2.0);
    unsafe {
        assert_eq!(fmi2DoStep(c, 0.0, 1.0, 1), OK, "{}", message());
        // θ₁ at t = 1 s on the path −30° (1 − cos πt): −60°, tracked within a degree.
        let hip = get(c, &[0])[0].to_degrees();
        assert!((hip + 60.0).abs() < 1.0, "hip {hip} deg");
        let rrd = CString::new("x.rrd").unwrap();
        assert_eq!(
            fmi2SetString(c, [0].as_ptr(), 1, [rrd.as_ptr()].as_ptr()),
            ERROR
        );
        assert!(message().contains("'rrd'"), "{}", message());
        fmi2FreeInstance(c);
    }
}

#[test]
fn runs_with_the_controller_inside_share_the_thread_and_stay_on_it() {
    // Each instance's run is a coroutine on the caller's thread whose loop is paced by a tap in a
    // thread-local slot: interleaved, each must still find only its own.
    let (dir, guid, layout) = unpacked("cable_leg_passive.toml", Mode::Inside);
    let truth: Vec<c_uint> = layout
        .refs(rehabsim::fmi::Causality::Truth)
        .iter()
        .map(|&i| i as c_uint)
        .collect();
    let h = layout.period_s;
    let step = |c: Fmi2Component, k: usize, n: usize| {
        let status = unsafe { fmi2DoStep(c, k as f64 * h, n as f64 * h, 1) };
        assert_eq!(status, OK, "{}", message());
        get(c, &truth)
    };
    let (a, b, solo) = (
        instantiate(dir.path(), &guid),
        instantiate(dir.path(), &guid),
        instantiate(dir.path(), &guid),
    );
    for c in [a, b, solo] {
        start(c, 2.0);
    }
    // a one period at a time, b three at a time, interleaved; solo alone.
    let mut ta = Vec::new();
    for k in 0..150 {
        ta.push(step(a, k, 1));
        if k % 3 == 0 && k < 147 {
            step(b, k, 3);
        }
    }
    let ts: Vec<Vec<f64>> = (0..150).map(|k| step(solo, k, 1)).collect();
    assert_eq!(ta, ts, "a's run differs from the same run alone");
    assert_eq!(
        step(b, 147, 3),
        ts[149],
        "b (three periods a step) at 1.5 s"
    );
    // Another thread may not step a run that lives on this one: an error, not a crash.
    let (addr, t) = (a as usize, 150.0 * h);
    let (status, said) = std::thread::spawn(move || {
        let s = unsafe { fmi2DoStep(addr as Fmi2Component, t, h, 1) };
        (s, message())
    })
    .join()
    .unwrap();
    assert_eq!(status, ERROR);
    assert!(said.contains("another thread"), "{said}");
    // The run is intact on its own thread.
    step(a, 150, 1);
    for c in [a, b, solo] {
        unsafe {
            assert_eq!(fmi2Terminate(c), OK);
            fmi2FreeInstance(c);
        }
    }
}

#[test]
fn resource_uris_are_decoded() {
    assert_eq!(uri_to_path("file:///a/b%20c"), PathBuf::from("/a/b c"));
    assert_eq!(uri_to_path("file:/a/b"), PathBuf::from("/a/b"));
    assert_eq!(uri_to_path("file://localhost/a"), PathBuf::from("/a"));
}

fn names(layout: &rehabsim::fmi::Layout, c: rehabsim::fmi::Causality) -> Vec<String> {
    layout
        .refs(c)
        .iter()
        .map(|&i| layout.reals[i].signal.name.clone())
        .collect()
}

#[test]
fn a_device_fmu_takes_an_effort_per_motor_then_a_tension_per_cable_and_gives_its_sensors() {
    use rehabsim::fmi::Causality::{Input, Output, Parameter};
    let (_dir, _, layout) = unpacked("device_reaching_passive.toml", Mode::External);
    assert_eq!(
        names(&layout, Input),
        ["motor.motor_a.effort", "motor.motor_b.effort"]
    );
    let mut expected = Vec::new();
    // The model's joint order: breadth-first from the root, parents before children.
    for j in ["motor_a", "motor_b", "elbow_a", "elbow_b"] {
        expected.push(format!("sensed.{j}.q"));
        expected.push(format!("sensed.{j}.qd"));
    }
    expected.extend(["brace.force.x".to_string(), "brace.force.z".to_string()]);
    assert_eq!(names(&layout, Output), expected);
    let unit = |n: &str| {
        let v = layout.reals.iter().find(|v| v.signal.name == n).unwrap();
        (v.signal.unit, v.signal.start)
    };
    assert_eq!(unit("motor.motor_a.effort"), ("N.m", 0.0));
    assert_eq!(unit("sensed.elbow_b.qd").0, "rad/s");
    assert_eq!(unit("brace.force.z").0, "N");
    assert_eq!(unit("human.brace_stiffness_n_per_m"), ("N/m", 3000.0));
    assert_eq!(unit("human.mass_kg"), ("kg", 75.0));
    assert!(names(&layout, Parameter).contains(&"physics.gravity_mps2".to_string()));
    // Inside: no inputs, the same parameters.
    let (_dir, _, inside) = unpacked("device_reaching_passive.toml", Mode::Inside);
    assert!(inside.refs(Input).is_empty() && inside.refs(Output).is_empty());
    assert_eq!(names(&inside, Parameter), names(&layout, Parameter));
    // A cable-driven device without a human: its four tensions, starting at f_min, and no brace.
    let (_dir, _, cables) = unpacked("device_cable_leg_passive.toml", Mode::External);
    let inputs: Vec<_> = cables
        .refs(Input)
        .iter()
        .map(|&i| {
            (
                cables.reals[i].signal.name.clone(),
                cables.reals[i].signal.start,
            )
        })
        .collect();
    let want: Vec<_> = (1..=4)
        .map(|k| (format!("cable.cable{k}.tension"), 0.1))
        .collect();
    assert_eq!(inputs, want);
    assert!(!names(&cables, Output)
        .iter()
        .any(|n| n.starts_with("brace")));
}

/// The library's own controller for a device scenario, outside the FMU, and the loop's clock:
/// the physics step and the steps per control period.
fn device_controller(
    scenario: &str,
    overrides: &[&str],
) -> (
    rehabsim::robots::device::controller::DeviceController,
    f64,
    u64,
) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let overrides: Vec<String> = overrides.iter().map(|o| o.to_string()).collect();
    let s = rehabsim::scenario::Scenario::load(&root.join(scenario), &overrides).unwrap();
    let setup = rehabsim::robots::device::Setup::new(&s).unwrap();
    let sc = &setup.schedule;
    (setup.controller(), sc.dt_s, sc.steps_per_control)
}

/// The admittance law reads the brace's load cell: through the FMU, its outputs.
#[test]
fn a_device_driven_through_its_fmu_by_the_library_controller_is_the_built_in_run_bit_for_bit() {
    use rehabsim::cosim::Controller;
    use rehabsim::fmi::Causality::{Input, Output, Truth};
    use rehabsim::robots::device::controller::Sensors;
    let scenario = "device_reaching_passive.toml";
    let over = [
        "controller.kind=\"admittance\"",
        "controller.admittance_mass_kg=2.0",
        "controller.admittance_damping_ns_per_m=40.0",
    ];
    let (dir, guid, layout) = unpacked_with(scenario, &over, Mode::External);
    let (dir_in, guid_in, inside) = unpacked_with(scenario, &over, Mode::Inside);
    let vr = |l: &rehabsim::fmi::Layout, c| -> Vec<c_uint> {
        l.refs(c).iter().map(|&i| i as c_uint).collect()
    };
    let (inputs, outputs) = (vr(&layout, Input), vr(&layout, Output));
    let (truth, truth_in) = (vr(&layout, Truth), vr(&inside, Truth));
    let (ext, int) = (
        instantiate(dir.path(), &guid),
        instantiate(dir_in.path(), &guid_in),
    );
    let stop = 2.0;
    start(ext, stop);
    start(int, stop);
    let (mut controller, dt, spc) = device_controller(scenario, &over);
    let (p, n) = (layout.period_s, 4);
    let q0 = get(int, &truth_in)[0];
    let mut brace = 0.0f64;
    for k in 0..(stop / p).round() as usize {
        let y = get(ext, &outputs);
        let sensors = Sensors {
            // The loop's own clock: control instant k is physics step k spc.
            t_s: (k as u64 * spc) as f64 * dt,
            q: (0..n).map(|i| y[2 * i]).collect(),
            qd: (0..n).map(|i| y[2 * i + 1]).collect(),
            brace_force_n: Some([y[2 * n], y[2 * n + 1]]),
        };
        brace = brace.max(y[2 * n].hypot(y[2 * n + 1]));
        let u = controller.update(&sensors).motor;
        assert_eq!(set(ext, &inputs, &u), OK);
        let t = k as f64 * p;
        unsafe {
            assert_eq!(fmi2DoStep(ext, t, p, 1), OK, "{}", message());
            assert_eq!(fmi2DoStep(int, t, p, 1), OK, "{}", message());
        }
        let (a, b) = (get(ext, &truth), get(int, &truth_in));
        assert_eq!(a, b, "truth at t = {} s", t + p);
    }
    // And it moved: 14 cm out in the first second, halfway back at 2 s.
    let q1 = get(int, &truth_in)[0];
    assert!((q1 - q0).abs() > 0.1, "motor_a {q0} -> {q1} rad");
    assert!(brace > 0.5, "largest brace force {brace} N");
    for c in [ext, int] {
        unsafe {
            assert_eq!(fmi2Terminate(c), OK);
            fmi2FreeInstance(c);
        }
    }
}
