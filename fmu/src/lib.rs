//! The FMI 2.0 co-simulation C functions of rehabsim's FMUs (`fmi2Instantiate`, `fmi2DoStep`,
//! ...): `binaries/linux64/rehabsim_fmu.so` inside every `.fmu` that `rehabsim fmu` writes.
//!
//! Each function is a thin shell over [`rehabsim::fmi::instance::Instance`]: it checks its
//! pointers, runs inside `catch_unwind` (no panic crosses the C boundary: one would be a fatal
//! status and a logged message), and reports an `Err` as `fmi2Error` with the message through
//! the importer's logger (`fmi2CallbackFunctions.logger`), always, whatever `loggingOn` says.
//! What FMI 2.0 co-simulation has and rehabsim does not (FMU state, directional derivatives,
//! input derivatives, asynchronous steps) returns `fmi2Error` with a message saying so.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use rehabsim::fmi::instance::{Instance, Status};
use std::cell::RefCell;
use std::ffi::{c_char, c_int, c_uint, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// `fmi2Status`.
pub type Fmi2Status = c_int;
/// `fmi2Component`.
pub type Fmi2Component = *mut c_void;

/// `fmi2CallbackLogger` (C-variadic: the message is a printf format; we pass `"%s"` and it).
pub type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char, ...);

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// The logger.
    pub logger: Option<Logger>,
    /// `allocateMemory` (unused: Rust allocates).
    pub allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    /// `freeMemory` (unused).
    pub free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    /// `stepFinished` (unused: steps are synchronous).
    pub step_finished: Option<unsafe extern "C" fn(*mut c_void, c_int)>,
    /// `componentEnvironment`, handed back to the logger.
    pub component_environment: *mut c_void,
}

const OK: Fmi2Status = Status::Ok as c_int;
const ERROR: Fmi2Status = Status::Error as c_int;
const FATAL: Fmi2Status = Status::Fatal as c_int;

thread_local! {
    /// The last message logged on this thread (for tests: an instantiation that failed has no
    /// component to ask).
    static LAST: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// The last message any instance logged on the calling thread.
pub fn last_message() -> Option<String> {
    LAST.with(|l| l.borrow().clone())
}

struct Component {
    instance: Instance,
    name: CString,
    logger: Option<Logger>,
    env: *mut c_void,
    /// Storage of the strings `fmi2GetString` hands out (valid until the next call).
    strings: Vec<CString>,
}

fn c_string(s: &str) -> CString {
    CString::new(s.replace('\0', " ")).unwrap_or_default()
}

fn log(logger: Option<Logger>, env: *mut c_void, name: &CStr, status: Status, message: &str) {
    LAST.with(|l| *l.borrow_mut() = Some(message.to_string()));
    let Some(logger) = logger else {
        return;
    };
    let category = match status {
        Status::Ok => c"logAll",
        Status::Warning => c"logStatusWarning",
        Status::Discard => c"logStatusDiscard",
        Status::Error => c"logStatusError",
        Status::Fatal => c"logStatusFatal",
    };
    let msg = c_string(message);
    // SAFETY: the importer's logger, called as fmi2CallbackLogger is declared, with a "%s"
    // format and one NUL-terminated string.
    unsafe {
        logger(
            env,
            name.as_ptr(),
            status as c_int,
            category.as_ptr(),
            c"%s".as_ptr(),
            msg.as_ptr(),
        )
    };
}

/// Runs `f` on the component behind `c`: a null pointer, an `Err` or a panic become a status
/// and a logged message.
unsafe fn with(
    c: Fmi2Component,
    what: &str,
    f: impl FnOnce(&mut Component) -> Result<(), String>,
) -> Fmi2Status {
    if c.is_null() {
        LAST.with(|l| *l.borrow_mut() = Some(format!("{what}: the component is NULL")));
        return ERROR;
    }
    // SAFETY: a non-null component is one fmi2Instantiate returned and fmi2FreeInstance has
    // not freed (the importer's side of the FMI contract).
    let comp = unsafe { &mut *(c as *mut Component) };
    match catch_unwind(AssertUnwindSafe(|| f(comp))) {
        Ok(Ok(())) => OK,
        Ok(Err(m)) => {
            log(
                comp.logger,
                comp.env,
                &comp.name,
                Status::Error,
                &format!("{what}: {m}"),
            );
            ERROR
        }
        Err(_) => {
            log(
                comp.logger,
                comp.env,
                &comp.name,
                Status::Fatal,
                &format!("{what}: internal error (a panic, caught)"),
            );
            FATAL
        }
    }
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the importer passes NUL-terminated strings.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> Result<&'a [T], String> {
    match (p.is_null(), n) {
        (_, 0) => Ok(&[]),
        (true, _) => Err("NULL array".into()),
        // SAFETY: the importer passes arrays of n elements.
        (false, _) => Ok(unsafe { std::slice::from_raw_parts(p, n) }),
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Result<&'a mut [T], String> {
    match (p.is_null(), n) {
        (_, 0) => Ok(&mut []),
        (true, _) => Err("NULL array".into()),
        // SAFETY: as for `slice`.
        (false, _) => Ok(unsafe { std::slice::from_raw_parts_mut(p, n) }),
    }
}

/// The folder a `file:` URI names (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`, with
/// %-escapes), or a plain path as it is.
pub fn uri_to_path(uri: &str) -> PathBuf {
    let rest = if let Some(r) = uri.strip_prefix("file://localhost") {
        r
    } else if let Some(r) = uri.strip_prefix("file://") {
        r
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else {
        uri
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    PathBuf::from(String::from_utf8_lossy(&out).into_owned())
}

/// `fmi2GetTypesPlatform`.
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: only co-simulation (`fmuType` = 1); NULL with a logged message when the
/// resources are missing or do not match `fmuGUID`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resource_location: *const c_char,
    functions: *const CallbackFunctions,
    _visible: c_int,
    _logging_on: c_int,
) -> Fmi2Component {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the importer's strings and callbacks (NULL allowed).
        let (name, guid, uri) =
            unsafe { (text(instance_name), text(guid), text(resource_location)) };
        let (logger, env) = match unsafe { functions.as_ref() } {
            Some(f) => (f.logger, f.component_environment),
            None => (None, std::ptr::null_mut()),
        };
        let cname = c_string(&name);
        let fail = |m: String| {
            log(
                logger,
                env,
                &cname,
                Status::Error,
                &format!("fmi2Instantiate: {m}"),
            );
            std::ptr::null_mut()
        };
        if fmu_type != 1 {
            return fail(format!(
                "fmuType = {fmu_type}: this FMU is for co-simulation only (fmi2CoSimulation = 1)"
            ));
        }
        if uri.is_empty() {
            return fail(
                "fmuResourceLocation is empty: the FMU needs its resources/ folder".into(),
            );
        }
        match Instance::new(&uri_to_path(&uri), &guid) {
            Ok(instance) => Box::into_raw(Box::new(Component {
                instance,
                name: cname.clone(),
                logger,
                env,
                strings: Vec::new(),
            })) as Fmi2Component,
            Err(m) => fail(m),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`: ends a run still going (without writing its recording).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: a component fmi2Instantiate returned, freed once.
        drop(unsafe { Box::from_raw(c as *mut Component) });
    }));
}

/// `fmi2SetDebugLogging`: accepted; errors are always logged.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    _on: c_int,
    _n: usize,
    _categories: *const *const c_char,
) -> Fmi2Status {
    unsafe { with(c, "fmi2SetDebugLogging", |_| Ok(())) }
}

/// `fmi2SetupExperiment`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: c_int,
    _tolerance: f64,
    start: f64,
    stop_defined: c_int,
    stop: f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SetupExperiment", |k| {
            k.instance
                .setup_experiment(start, (stop_defined != 0).then_some(stop))
        })
    }
}

/// `fmi2EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with(c, "fmi2EnterInitializationMode", |k| {
            k.instance.enter_initialization()
        })
    }
}

/// `fmi2ExitInitializationMode`: the run starts; the outputs at t = 0 are ready.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with(c, "fmi2ExitInitializationMode", |k| {
            k.instance.exit_initialization()
        })
    }
}

/// `fmi2Terminate`: ends the run, writes the recording `rrd` names.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    unsafe { with(c, "fmi2Terminate", |k| k.instance.terminate()) }
}

/// `fmi2Reset`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    unsafe { with(c, "fmi2Reset", |k| k.instance.reset()) }
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    value: *mut f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetReal", |k| {
            let (vr, out) = (slice(vr, n)?, slice_mut(value, n)?);
            k.instance.get_real(vr, out)
        })
    }
}

/// `fmi2SetReal`: a NaN, an unknown reference or an output is an error naming the variable.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    value: *const f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SetReal", |k| {
            let (vr, v) = (slice(vr, n)?, slice(value, n)?);
            k.instance.set_real(vr, v)
        })
    }
}

/// `fmi2GetString` (value reference 0: `rrd`).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    value: *mut *const c_char,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetString", |k| {
            let (vr, out) = (slice(vr, n)?, slice_mut(value, n)?);
            k.strings = k
                .instance
                .get_string(vr)?
                .iter()
                .map(|s| c_string(s))
                .collect();
            for (o, s) in out.iter_mut().zip(&k.strings) {
                *o = s.as_ptr();
            }
            Ok(())
        })
    }
}

/// `fmi2SetString` (value reference 0: `rrd`).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    value: *const *const c_char,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SetString", |k| {
            let (vr, v) = (slice(vr, n)?, slice(value, n)?);
            let v: Vec<String> = v.iter().map(|&p| text(p)).collect();
            k.instance.set_string(vr, &v)
        })
    }
}

fn no_such(kind: &str, vr: &[c_uint]) -> Result<(), String> {
    match vr.first() {
        Some(v) => Err(format!(
            "unknown {kind} value reference {v} (this FMU has no {kind} variables)"
        )),
        None => Ok(()),
    }
}

/// `fmi2GetInteger`: the FMU has no Integer variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _v: *mut c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetInteger", |_| no_such("Integer", slice(vr, n)?)) }
}

/// `fmi2SetInteger`: the FMU has no Integer variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _v: *const c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2SetInteger", |_| no_such("Integer", slice(vr, n)?)) }
}

/// `fmi2GetBoolean`: the FMU has no Boolean variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _v: *mut c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetBoolean", |_| no_such("Boolean", slice(vr, n)?)) }
}

/// `fmi2SetBoolean`: the FMU has no Boolean variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const c_uint,
    n: usize,
    _v: *const c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2SetBoolean", |_| no_such("Boolean", slice(vr, n)?)) }
}

/// `fmi2DoStep`: `h` a whole number of control periods; waits until the run reaches t + h.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    t: f64,
    h: f64,
    _no_set_prior_state: c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2DoStep", |k| k.instance.do_step(t, h)) }
}

/// `fmi2CancelStep`: steps are synchronous, there is none to cancel.
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with(c, "fmi2CancelStep", |_| {
            Err("steps are synchronous; there is none to cancel".into())
        })
    }
}

fn unsupported(what: &str) -> Result<(), String> {
    Err(format!(
        "{what} is not supported by this FMU (see its modelDescription.xml capability flags)"
    ))
}

/// `fmi2GetFMUstate`: not supported (`canGetAndSetFMUstate="false"`).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, _s: *mut *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetFMUstate", |_| {
            unsupported("saving the FMU state")
        })
    }
}

/// `fmi2SetFMUstate`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, _s: *mut c_void) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SetFMUstate", |_| {
            unsupported("restoring an FMU state")
        })
    }
}

/// `fmi2FreeFMUstate`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(c: Fmi2Component, _s: *mut *mut c_void) -> Fmi2Status {
    unsafe { with(c, "fmi2FreeFMUstate", |_| unsupported("an FMU state")) }
}

/// `fmi2SerializedFMUstateSize`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    _s: *mut c_void,
    _n: *mut usize,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SerializedFMUstateSize", |_| {
            unsupported("serialising the FMU state")
        })
    }
}

/// `fmi2SerializeFMUstate`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    _s: *mut c_void,
    _b: *mut u8,
    _n: usize,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SerializeFMUstate", |_| {
            unsupported("serialising the FMU state")
        })
    }
}

/// `fmi2DeSerializeFMUstate`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    _b: *const u8,
    _n: usize,
    _s: *mut *mut c_void,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2DeSerializeFMUstate", |_| {
            unsupported("deserialising an FMU state")
        })
    }
}

/// `fmi2GetDirectionalDerivative`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _a: *const c_uint,
    _na: usize,
    _b: *const c_uint,
    _nb: usize,
    _dv: *const f64,
    _out: *mut f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetDirectionalDerivative", |_| {
            unsupported("directional derivatives")
        })
    }
}

/// `fmi2SetRealInputDerivatives`: not supported (`canInterpolateInputs="false"`).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *const f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2SetRealInputDerivatives", |_| {
            unsupported("input derivatives")
        })
    }
}

/// `fmi2GetRealOutputDerivatives`: not supported.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const c_uint,
    _n: usize,
    _o: *const c_int,
    _v: *mut f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetRealOutputDerivatives", |_| {
            unsupported("output derivatives")
        })
    }
}

/// `fmi2GetStatus`: no asynchronous step, nothing pending.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStatus(
    c: Fmi2Component,
    _kind: c_int,
    _v: *mut c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetStatus", |_| unsupported("asynchronous status")) }
}

/// `fmi2GetRealStatus`: the last successful time is the FMU's time (`fmi2LastSuccessfulTime`).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealStatus(
    c: Fmi2Component,
    kind: c_int,
    v: *mut f64,
) -> Fmi2Status {
    unsafe {
        with(c, "fmi2GetRealStatus", |k| match (kind, v.is_null()) {
            (2, false) => {
                *v = k.instance.time_s();
                Ok(())
            }
            _ => unsupported("this status kind"),
        })
    }
}

/// `fmi2GetIntegerStatus`: none.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetIntegerStatus(
    c: Fmi2Component,
    _kind: c_int,
    _v: *mut c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetIntegerStatus", |_| unsupported("integer status")) }
}

/// `fmi2GetBooleanStatus`: none (steps are never terminated early by the FMU's choice).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBooleanStatus(
    c: Fmi2Component,
    _kind: c_int,
    _v: *mut c_int,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetBooleanStatus", |_| unsupported("boolean status")) }
}

/// `fmi2GetStringStatus`: none.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetStringStatus(
    c: Fmi2Component,
    _kind: c_int,
    _v: *mut *const c_char,
) -> Fmi2Status {
    unsafe { with(c, "fmi2GetStringStatus", |_| unsupported("string status")) }
}
