//! The FMI 3.0 C API (signatures of the standard's `fmi3FunctionTypes.h`): thin wrappers
//! around [`Instance`].
//!
//! The unsafe surface is this module only, and three kinds of operation:
//! - turning the master's pointer and length arguments into slices (`slice`, `slice_mut`),
//!   null checked;
//! - the instance handle: `Box<Handle>` given to the master as `fmi3Instance` and taken back
//!   in `with` and `fmi3FreeInstance` (the master passes only handles it got and does not
//!   use one after freeing it, FMI 3.0 section 2.3);
//! - calling the master's logger with NUL-terminated strings.
//!
//! Every call runs inside `catch_unwind`: an error is logged and returned as `fmi3Error`,
//! never a crash of the host. Functions of model exchange, scheduled execution, clocks and
//! event mode are exported (a master may look them all up) and refuse with a message.

#![allow(unsafe_code)]
// Safety of every exported function: its arguments as FMI 3.0 specifies them (pointers to
// the stated number of values, an instance of fmi3InstantiateCoSimulation, a state of this
// FMU), the contract of any FMI master; stated once here.
#![allow(clippy::missing_safety_doc)]
// the signatures are the standard's
#![allow(clippy::too_many_arguments)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::instance::{FmuState, Instance, LogSink, Status};
use crate::variables::Type;

/// `fmi3LogMessageCallback`.
pub type LogMessage = Option<unsafe extern "C" fn(*mut c_void, i32, *const c_char, *const c_char)>;

/// What `fmi3Instance` points to.
struct Handle {
    inst: Instance,
}

const OK: i32 = Status::Ok as i32;
const ERROR: i32 = Status::Error as i32;

/// `ptr[..n]`, or an error for a null `ptr` with `n > 0`.
///
/// # Safety
/// `ptr` must point to `n` valid values for the duration of the call (the FMI contract).
unsafe fn slice<'a, T>(ptr: *const T, n: usize, what: &str) -> Result<&'a [T], String> {
    if n == 0 {
        Ok(&[])
    } else if ptr.is_null() {
        Err(format!("{what} is a null pointer"))
    } else {
        // SAFETY: non-null, and the caller guarantees n valid elements
        Ok(unsafe { std::slice::from_raw_parts(ptr, n) })
    }
}

/// `slice`, mutable.
///
/// # Safety
/// As `slice`, and nothing else may access the values during the call.
unsafe fn slice_mut<'a, T>(ptr: *mut T, n: usize, what: &str) -> Result<&'a mut [T], String> {
    if n == 0 {
        Ok(&mut [])
    } else if ptr.is_null() {
        Err(format!("{what} is a null pointer"))
    } else {
        // SAFETY: non-null, and the caller guarantees n valid, unaliased elements
        Ok(unsafe { std::slice::from_raw_parts_mut(ptr, n) })
    }
}

fn text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: the master passes NUL-terminated strings (FMI 3.0 fmi3String)
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The logger sink calling the master's `logMessage` with its `env`.
fn sink(log: LogMessage, env: *mut c_void) -> LogSink {
    let env = env as usize;
    Box::new(move |status, category, message| {
        if let Some(f) = log {
            let c = CString::new(category.replace('\0', " ")).unwrap_or_default();
            let m = CString::new(message.replace('\0', " ")).unwrap_or_default();
            // SAFETY: the master's callback, with the environment it gave, and strings that
            // live for the call
            unsafe { f(env as *mut c_void, status as i32, c.as_ptr(), m.as_ptr()) };
        }
    })
}

fn panic_text(p: Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `body` on the instance behind `instance`: its error (or a panic) is logged with the
/// function's name `f` and returned as fmi3Error.
fn with(
    instance: *mut c_void,
    f: &str,
    body: impl FnOnce(&mut Instance) -> Result<(), String>,
) -> i32 {
    if instance.is_null() {
        return ERROR;
    }
    // SAFETY: a handle of fmi3InstantiateCoSimulation, not freed (see the module docs)
    let h = unsafe { &mut *(instance as *mut Handle) };
    let r = catch_unwind(AssertUnwindSafe(|| body(&mut h.inst)));
    let msg = match r {
        Ok(Ok(())) => return OK,
        Ok(Err(m)) => m,
        Err(p) => format!("internal error (please report it): {}", panic_text(p)),
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        h.inst
            .log(Status::Error, "logStatusError", &format!("{f}: {msg}"))
    }));
    ERROR
}

/// `fmi3GetVersion`.
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging` (the categories are not filtered: debug messages are few).
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: *mut c_void,
    logging_on: bool,
    _n_categories: usize,
    _categories: *const *const c_char,
) -> i32 {
    with(instance, "fmi3SetDebugLogging", |i| {
        i.set_debug_logging(logging_on);
        Ok(())
    })
}

/// `fmi3InstantiateCoSimulation`: reads `resources/scenario.toml` of `resourcePath`.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: *const c_char,
    instantiation_token: *const c_char,
    resource_path: *const c_char,
    _visible: bool,
    logging_on: bool,
    event_mode_used: bool,
    _early_return_allowed: bool,
    _required_intermediate_variables: *const u32,
    _n_required_intermediate_variables: usize,
    instance_environment: *mut c_void,
    log_message: LogMessage,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let name = text(instance_name).unwrap_or_else(|| "tophammer".into());
        let mut log = sink(log_message, instance_environment);
        let fail = |log: &mut LogSink, m: String| {
            log(
                Status::Error,
                "logStatusError",
                &format!("{name}: fmi3InstantiateCoSimulation: {m}"),
            );
            std::ptr::null_mut()
        };
        if event_mode_used {
            return fail(
                &mut log,
                "event mode is not offered (hasEventMode = false)".into(),
            );
        }
        let Some(dir) = text(resource_path) else {
            return fail(
                &mut log,
                "resourcePath is null: the FMU needs its resources/scenario.toml".into(),
            );
        };
        let token = text(instantiation_token).unwrap_or_default();
        match Instance::new(&name, &token, &PathBuf::from(dir), log) {
            Ok(mut inst) => {
                inst.set_debug_logging(logging_on);
                Box::into_raw(Box::new(Handle { inst })) as *mut c_void
            }
            Err(m) => fail(&mut sink(log_message, instance_environment), m),
        }
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// `fmi3FreeInstance`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if !instance.is_null() {
        // SAFETY: a handle of fmi3InstantiateCoSimulation, freed once (module docs)
        let _ = catch_unwind(AssertUnwindSafe(|| {
            drop(unsafe { Box::from_raw(instance as *mut Handle) })
        }));
    }
}

/// `fmi3EnterInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: *mut c_void,
    _tolerance_defined: bool,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: bool,
    _stop_time: f64,
) -> i32 {
    with(instance, "fmi3EnterInitializationMode", |i| {
        i.enter_initialization(start_time)
    })
}

/// `fmi3ExitInitializationMode`: builds the drill.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> i32 {
    with(
        instance,
        "fmi3ExitInitializationMode",
        Instance::exit_initialization,
    )
}

/// `fmi3EnterStepMode`: the instance is in step mode after initialization already.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> i32 {
    with(instance, "fmi3EnterStepMode", |i| {
        if i.mode() == crate::Mode::Step {
            Ok(())
        } else {
            Err(format!("not allowed in mode {:?}", i.mode()))
        }
    })
}

/// `fmi3Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> i32 {
    with(instance, "fmi3Terminate", Instance::terminate)
}

/// `fmi3Reset`.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> i32 {
    with(instance, "fmi3Reset", |i| {
        i.reset();
        Ok(())
    })
}

fn get_values(
    instance: *mut c_void,
    f: &str,
    ty: Type,
    vrs: *const u32,
    nvr: usize,
    out: *mut f64,
    n: usize,
) -> i32 {
    with(instance, f, |i| {
        // SAFETY: the master's arrays of nvr references and n values (FMI contract)
        let (vrs, out) = unsafe {
            (
                slice(vrs, nvr, "valueReferences")?,
                slice_mut(out, n, "values")?,
            )
        };
        i.get(ty, vrs, out)
    })
}

fn set_values(
    instance: *mut c_void,
    f: &str,
    ty: Type,
    vrs: *const u32,
    nvr: usize,
    x: &[f64],
) -> i32 {
    with(instance, f, |i| {
        // SAFETY: the master's array of nvr references (FMI contract)
        let vrs = unsafe { slice(vrs, nvr, "valueReferences")? };
        i.set(ty, vrs, x)
    })
}

/// `fmi3GetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *mut f64,
    n: usize,
) -> i32 {
    get_values(
        instance,
        "fmi3GetFloat64",
        Type::Float64,
        vrs,
        nvr,
        values,
        n,
    )
}

/// `fmi3SetFloat64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *const f64,
    n: usize,
) -> i32 {
    // SAFETY: the master's array of n values (FMI contract)
    match unsafe { slice(values, n, "values") } {
        Ok(x) => set_values(instance, "fmi3SetFloat64", Type::Float64, vrs, nvr, x),
        Err(m) => with(instance, "fmi3SetFloat64", |_| Err(m)),
    }
}

/// `fmi3GetUInt64` (the counts and the mode numbers).
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt64(
    instance: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *mut u64,
    n: usize,
) -> i32 {
    let mut buf = vec![0.0; n];
    let s = get_values(
        instance,
        "fmi3GetUInt64",
        Type::UInt64,
        vrs,
        nvr,
        buf.as_mut_ptr(),
        n,
    );
    if s == OK {
        let r = with(instance, "fmi3GetUInt64", |_| {
            // SAFETY: the master's array of n values (FMI contract)
            let out = unsafe { slice_mut(values, n, "values")? };
            for (o, b) in out.iter_mut().zip(&buf) {
                *o = *b as u64;
            }
            Ok(())
        });
        return r;
    }
    s
}

/// `fmi3SetUInt64`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt64(
    instance: *mut c_void,
    vrs: *const u32,
    nvr: usize,
    values: *const u64,
    n: usize,
) -> i32 {
    // SAFETY: the master's array of n values (FMI contract)
    match unsafe { slice(values, n, "values") } {
        Ok(x) => {
            let x: Vec<f64> = x.iter().map(|&v| v as f64).collect();
            set_values(instance, "fmi3SetUInt64", Type::UInt64, vrs, nvr, &x)
        }
        Err(m) => with(instance, "fmi3SetUInt64", |_| Err(m)),
    }
}

/// `fmi3DoStep`: never returns early, never requests event handling or termination.
#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: bool,
    event_handling_needed: *mut bool,
    terminate_simulation: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> i32 {
    with(instance, "fmi3DoStep", |i| {
        let r = i.do_step(current_communication_point, communication_step_size);
        let t = i.time();
        // SAFETY: the master's out-arguments, each one value or null
        unsafe {
            for p in [event_handling_needed, terminate_simulation, early_return] {
                if !p.is_null() {
                    *p = false;
                }
            }
            if !last_successful_time.is_null() {
                *last_successful_time = t;
            }
        }
        r
    })
}

/// `fmi3GetFMUState`: a new state, or `*state` overwritten if it is one.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(instance: *mut c_void, state: *mut *mut c_void) -> i32 {
    with(instance, "fmi3GetFMUState", |i| {
        if state.is_null() {
            return Err("FMUState is a null pointer".into());
        }
        let st = i.get_state()?;
        // SAFETY: the master's out-argument; a non-null *state is a state of this FMU
        unsafe {
            if (*state).is_null() {
                *state = Box::into_raw(Box::new(st)) as *mut c_void;
            } else {
                *(*state as *mut FmuState) = st;
            }
        }
        Ok(())
    })
}

/// `fmi3SetFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(instance: *mut c_void, state: *mut c_void) -> i32 {
    with(instance, "fmi3SetFMUState", |i| {
        if state.is_null() {
            return Err("FMUState is a null pointer".into());
        }
        // SAFETY: a state of fmi3GetFMUState or fmi3DeserializeFMUState, not freed
        let st = unsafe { &*(state as *const FmuState) };
        i.set_state(st)
    })
}

/// `fmi3FreeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(instance: *mut c_void, state: *mut *mut c_void) -> i32 {
    with(instance, "fmi3FreeFMUState", |_| {
        if !state.is_null() {
            // SAFETY: the master's pointer to a state of this FMU (or null), freed once
            unsafe {
                if !(*state).is_null() {
                    drop(Box::from_raw(*state as *mut FmuState));
                }
                *state = std::ptr::null_mut();
            }
        }
        Ok(())
    })
}

fn serialized(i: &Instance, state: *mut c_void) -> Result<Vec<u8>, String> {
    if state.is_null() {
        return Err("FMUState is a null pointer".into());
    }
    // SAFETY: a state of fmi3GetFMUState or fmi3DeserializeFMUState, not freed
    i.serialize(unsafe { &*(state as *const FmuState) })
}

/// `fmi3SerializedFMUStateSize`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> i32 {
    with(instance, "fmi3SerializedFMUStateSize", |i| {
        let n = serialized(i, state)?.len();
        // SAFETY: the master's out-argument, one value
        unsafe { *slice_mut(size, 1, "size")?.as_mut_ptr() = n };
        Ok(())
    })
}

/// `fmi3SerializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: *mut c_void,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> i32 {
    with(instance, "fmi3SerializeFMUState", |i| {
        let b = serialized(i, state)?;
        if b.len() != size {
            return Err(format!(
                "size = {size}, but the state is {} bytes (fmi3SerializedFMUStateSize)",
                b.len()
            ));
        }
        // SAFETY: the master's buffer of `size` bytes
        unsafe { slice_mut(bytes, size, "serializedState")? }.copy_from_slice(&b);
        Ok(())
    })
}

/// `fmi3DeserializeFMUState`.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: *mut c_void,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> i32 {
    with(instance, "fmi3DeserializeFMUState", |i| {
        // SAFETY: the master's buffer of `size` bytes
        let st = i.deserialize(unsafe { slice(bytes, size, "serializedState")? })?;
        if state.is_null() {
            return Err("FMUState is a null pointer".into());
        }
        // SAFETY: the master's out-argument
        unsafe { *state = Box::into_raw(Box::new(st)) as *mut c_void };
        Ok(())
    })
}

/// Exports functions that refuse: `name(instance, args...)` returns fmi3Error, or fmi3OK
/// when given no value reference (`nvr`), with a message naming what is not offered.
macro_rules! refused {
    ($why:literal: $( $name:ident ( $($arg:ident : $ty:ty),* ) $(nvr $nvr:ident)?; )+) => {
        $(
            #[doc = concat!("`", stringify!($name), "`: refused (", $why, ").")]
            #[no_mangle]
            pub unsafe extern "C" fn $name(instance: *mut c_void, $($arg: $ty),*) -> i32 {
                $( if $nvr == 0 { return OK; } )?
                $( let _ = $arg; )*
                with(instance, stringify!($name), |_| Err($why.into()))
            }
        )+
    };
}

refused! {
    "no variable of this type: the FMU's variables are Float64 and UInt64":
    fmi3GetFloat32(v: *const u32, nvr: usize, x: *mut f32, n: usize) nvr nvr;
    fmi3GetInt8(v: *const u32, nvr: usize, x: *mut i8, n: usize) nvr nvr;
    fmi3GetUInt8(v: *const u32, nvr: usize, x: *mut u8, n: usize) nvr nvr;
    fmi3GetInt16(v: *const u32, nvr: usize, x: *mut i16, n: usize) nvr nvr;
    fmi3GetUInt16(v: *const u32, nvr: usize, x: *mut u16, n: usize) nvr nvr;
    fmi3GetInt32(v: *const u32, nvr: usize, x: *mut i32, n: usize) nvr nvr;
    fmi3GetUInt32(v: *const u32, nvr: usize, x: *mut u32, n: usize) nvr nvr;
    fmi3GetInt64(v: *const u32, nvr: usize, x: *mut i64, n: usize) nvr nvr;
    fmi3GetBoolean(v: *const u32, nvr: usize, x: *mut bool, n: usize) nvr nvr;
    fmi3GetString(v: *const u32, nvr: usize, x: *mut *const c_char, n: usize) nvr nvr;
    fmi3GetBinary(v: *const u32, nvr: usize, sizes: *mut usize, x: *mut *const u8, n: usize) nvr nvr;
    fmi3GetClock(v: *const u32, nvr: usize, x: *mut bool) nvr nvr;
    fmi3SetFloat32(v: *const u32, nvr: usize, x: *const f32, n: usize) nvr nvr;
    fmi3SetInt8(v: *const u32, nvr: usize, x: *const i8, n: usize) nvr nvr;
    fmi3SetUInt8(v: *const u32, nvr: usize, x: *const u8, n: usize) nvr nvr;
    fmi3SetInt16(v: *const u32, nvr: usize, x: *const i16, n: usize) nvr nvr;
    fmi3SetUInt16(v: *const u32, nvr: usize, x: *const u16, n: usize) nvr nvr;
    fmi3SetInt32(v: *const u32, nvr: usize, x: *const i32, n: usize) nvr nvr;
    fmi3SetUInt32(v: *const u32, nvr: usize, x: *const u32, n: usize) nvr nvr;
    fmi3SetInt64(v: *const u32, nvr: usize, x: *const i64, n: usize) nvr nvr;
    fmi3SetBoolean(v: *const u32, nvr: usize, x: *const bool, n: usize) nvr nvr;
    fmi3SetString(v: *const u32, nvr: usize, x: *const *const c_char, n: usize) nvr nvr;
    fmi3SetBinary(v: *const u32, nvr: usize, sizes: *const usize, x: *const *const u8, n: usize) nvr nvr;
    fmi3SetClock(v: *const u32, nvr: usize, x: *const bool) nvr nvr;
}

refused! {
    "a co-simulation FMU without event mode, clocks or derivatives offers no such function":
    fmi3GetNumberOfVariableDependencies(vr: u32, n: *mut usize);
    fmi3GetVariableDependencies(vr: u32, e: *mut usize, i: *mut u32, ei: *mut usize, k: *mut i32, n: usize);
    fmi3GetDirectionalDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
    fmi3GetAdjointDerivative(u: *const u32, nu: usize, k: *const u32, nk: usize, s: *const f64, ns: usize, o: *mut f64, no: usize);
    fmi3EnterConfigurationMode();
    fmi3ExitConfigurationMode();
    fmi3GetIntervalDecimal(v: *const u32, nvr: usize, x: *mut f64, q: *mut i32);
    fmi3GetIntervalFraction(v: *const u32, nvr: usize, c: *mut u64, r: *mut u64, q: *mut i32);
    fmi3GetShiftDecimal(v: *const u32, nvr: usize, x: *mut f64);
    fmi3GetShiftFraction(v: *const u32, nvr: usize, c: *mut u64, r: *mut u64);
    fmi3SetIntervalDecimal(v: *const u32, nvr: usize, x: *const f64);
    fmi3SetIntervalFraction(v: *const u32, nvr: usize, c: *const u64, r: *const u64);
    fmi3SetShiftDecimal(v: *const u32, nvr: usize, x: *const f64);
    fmi3SetShiftFraction(v: *const u32, nvr: usize, c: *const u64, r: *const u64);
    fmi3EvaluateDiscreteStates();
    fmi3UpdateDiscreteStates(a: *mut bool, b: *mut bool, c: *mut bool, d: *mut bool, e: *mut bool, t: *mut f64);
    fmi3EnterEventMode();
    fmi3GetOutputDerivatives(v: *const u32, nvr: usize, o: *const i32, x: *mut f64, n: usize);
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(no_set: bool, enter: *mut bool, term: *mut bool);
    fmi3SetTime(t: f64);
    fmi3SetContinuousStates(x: *const f64, n: usize);
    fmi3GetContinuousStateDerivatives(x: *mut f64, n: usize);
    fmi3GetEventIndicators(x: *mut f64, n: usize);
    fmi3GetContinuousStates(x: *mut f64, n: usize);
    fmi3GetNominalsOfContinuousStates(x: *mut f64, n: usize);
    fmi3GetNumberOfEventIndicators(n: *mut usize);
    fmi3GetNumberOfContinuousStates(n: *mut usize);
    fmi3ActivateModelPartition(clock: u32, t: f64);
}

/// `fmi3InstantiateModelExchange`: refused (a co-simulation FMU), null.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: LogMessage,
) -> *mut c_void {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        sink(log, env)(
            Status::Error,
            "logStatusError",
            "fmi3InstantiateModelExchange: a co-simulation FMU only",
        );
    }));
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: refused (a co-simulation FMU), null.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: *const c_char,
    _token: *const c_char,
    _resource_path: *const c_char,
    _visible: bool,
    _logging_on: bool,
    env: *mut c_void,
    log: LogMessage,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> *mut c_void {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        sink(log, env)(
            Status::Error,
            "logStatusError",
            "fmi3InstantiateScheduledExecution: a co-simulation FMU only",
        );
    }));
    std::ptr::null_mut()
}
