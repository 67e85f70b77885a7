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
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let scenario = root.join("scenarios").join(scenario);
    let req = Request {
        scenario: scenario.clone(),
        overrides: Vec::new(),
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
