//! A minimal FMI 3.0 master over the FMU's C functions (called in-process, as a master calls
//! them from the shared library): instantiate from a resources folder written for a scenario,
//! set and get by name, step, save and restore states, and the messages the logger got.

#![allow(unsafe_code, dead_code)]
// the helpers pass states the FMU gave back to it
#![allow(clippy::not_unsafe_ptr_arg_deref)]

use std::cell::RefCell;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::{Path, PathBuf};

use tophammer::scenario::Scenario;
use tophammer_fmu::ffi::*;
use tophammer_fmu::variables::{variables, Variable};
use tophammer_fmu::{instantiation_token, package, SCENARIO_FILE};

/// fmi3OK.
pub const OK: i32 = 0;
/// fmi3Error.
pub const ERROR: i32 = 3;

/// The paper scenario, lean for tests: 20 axial modes (the stress wave's detail does not
/// matter to the coupling checked here) and `extra` overrides.
pub fn lean_paper(extra: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper.toml");
    let mut set = vec!["drill_string.modes.axial=20".to_string()];
    set.extend(extra.iter().map(|s| s.to_string()));
    Scenario::load(&path, &set).expect("the paper scenario loads")
}

/// A resources folder holding `sc` as the FMU embeds it, unique to `tag` and this process.
pub fn resources(sc: &Scenario, tag: &str) -> (PathBuf, String) {
    let dir = std::env::temp_dir().join(format!("tophammer-fmu-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temporary folder");
    let text = package::scenario_text(sc).expect("scenario as TOML");
    std::fs::write(dir.join(SCENARIO_FILE), &text).expect("scenario written");
    let token = instantiation_token(&text);
    (dir, token)
}

extern "C" fn logger(
    env: *mut c_void,
    status: i32,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the boxed log of the Master that instantiated (alive as long as the
    // instance); the strings are NUL-terminated for the call
    let log = unsafe { &*(env as *const RefCell<Vec<String>>) };
    let (c, m) = unsafe { (CStr::from_ptr(category), CStr::from_ptr(message)) };
    log.borrow_mut().push(format!(
        "[{status}] {}: {}",
        c.to_string_lossy(),
        m.to_string_lossy()
    ));
}

/// One instance and its log.
pub struct Master {
    /// The instance (null if instantiation failed).
    pub inst: *mut c_void,
    /// The logger's messages.
    pub log: Box<RefCell<Vec<String>>>,
    /// The FMU's variables.
    pub vars: Vec<Variable>,
}

impl Master {
    /// Instantiates the FMU of `sc` (resources written under `tag`); not yet initialised.
    pub fn instantiate(sc: &Scenario, tag: &str) -> Self {
        let (dir, token) = resources(sc, tag);
        let embedded = Scenario::from_toml_str(
            &std::fs::read_to_string(dir.join(SCENARIO_FILE)).unwrap(),
            &dir.join(SCENARIO_FILE),
            &[],
        )
        .unwrap();
        Self::instantiate_with(&dir, &token, tag, variables(&embedded).unwrap())
    }

    /// Instantiates from `dir` with `token`.
    pub fn instantiate_with(dir: &Path, token: &str, name: &str, vars: Vec<Variable>) -> Self {
        let log = Box::new(RefCell::new(Vec::new()));
        let env = &*log as *const RefCell<Vec<String>> as *mut c_void;
        let name = CString::new(name).unwrap();
        let token = CString::new(token).unwrap();
        let res = CString::new(format!("{}/", dir.display())).unwrap();
        let inst = unsafe {
            fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                res.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                Some(logger),
                std::ptr::null(),
            )
        };
        Self { inst, log, vars }
    }

    /// Instantiated, initialised and in step mode.
    pub fn started(sc: &Scenario, tag: &str) -> Self {
        let m = Self::instantiate(sc, tag);
        assert!(!m.inst.is_null(), "instantiation failed: {:?}", m.log);
        m.init();
        m
    }

    /// The messages logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.log.borrow().clone()
    }

    /// The last message.
    pub fn last_message(&self) -> String {
        self.log.borrow().last().cloned().unwrap_or_default()
    }

    /// Enters and exits initialization mode at t = 0.
    pub fn init(&self) {
        assert_eq!(
            unsafe { fmi3EnterInitializationMode(self.inst, false, 0.0, 0.0, false, 0.0) },
            OK,
            "{:?}",
            self.messages()
        );
        assert_eq!(
            unsafe { fmi3ExitInitializationMode(self.inst) },
            OK,
            "{:?}",
            self.messages()
        );
    }

    /// The value reference of variable `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("no variable {name}"))
            .vr
    }

    /// Float64 `name`.
    pub fn get(&self, name: &str) -> f64 {
        let vr = [self.vr(name)];
        let mut x = [0.0];
        assert_eq!(
            unsafe { fmi3GetFloat64(self.inst, vr.as_ptr(), 1, x.as_mut_ptr(), 1) },
            OK,
            "get {name}: {:?}",
            self.messages()
        );
        x[0]
    }

    /// UInt64 `name`.
    pub fn get_u64(&self, name: &str) -> u64 {
        let vr = [self.vr(name)];
        let mut x = [0u64];
        assert_eq!(
            unsafe { fmi3GetUInt64(self.inst, vr.as_ptr(), 1, x.as_mut_ptr(), 1) },
            OK,
            "get {name}: {:?}",
            self.messages()
        );
        x[0]
    }

    /// Sets Float64 `name`; the status.
    pub fn set(&self, name: &str, x: f64) -> i32 {
        let vr = [self.vr(name)];
        unsafe { fmi3SetFloat64(self.inst, vr.as_ptr(), 1, [x].as_ptr(), 1) }
    }

    /// Every output, by value reference order.
    pub fn outputs(&self) -> Vec<f64> {
        let vrs: Vec<u32> = self
            .vars
            .iter()
            .filter(|v| {
                v.causality == tophammer_fmu::variables::Causality::Output
                    && v.ty == tophammer_fmu::variables::Type::Float64
            })
            .map(|v| v.vr)
            .collect();
        let mut x = vec![0.0; vrs.len()];
        assert_eq!(
            unsafe { fmi3GetFloat64(self.inst, vrs.as_ptr(), vrs.len(), x.as_mut_ptr(), x.len()) },
            OK,
            "{:?}",
            self.messages()
        );
        x
    }

    /// One communication step from `t` over `h`; the status.
    pub fn step(&self, t: f64, h: f64) -> i32 {
        let (mut a, mut b, mut c, mut last) = (true, true, true, 0.0);
        unsafe { fmi3DoStep(self.inst, t, h, true, &mut a, &mut b, &mut c, &mut last) }
    }

    /// The current time.
    pub fn time(&self) -> f64 {
        self.get("time")
    }

    /// A saved state.
    pub fn save(&self) -> *mut c_void {
        let mut s = std::ptr::null_mut();
        assert_eq!(
            unsafe { fmi3GetFMUState(self.inst, &mut s) },
            OK,
            "{:?}",
            self.messages()
        );
        s
    }

    /// Restores `s`.
    pub fn restore(&self, s: *mut c_void) {
        assert_eq!(
            unsafe { fmi3SetFMUState(self.inst, s) },
            OK,
            "{:?}",
            self.messages()
        );
    }

    /// `s` serialised.
    pub fn serialize(&self, s: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            unsafe { fmi3SerializedFMUStateSize(self.inst, s, &mut n) },
            OK,
            "{:?}",
            self.messages()
        );
        let mut b = vec![0u8; n];
        assert_eq!(
            unsafe { fmi3SerializeFMUState(self.inst, s, b.as_mut_ptr(), n) },
            OK,
            "{:?}",
            self.messages()
        );
        b
    }

    /// A state from bytes; the status and the state.
    pub fn deserialize(&self, b: &[u8]) -> (i32, *mut c_void) {
        let mut s = std::ptr::null_mut();
        let r = unsafe { fmi3DeserializeFMUState(self.inst, b.as_ptr(), b.len(), &mut s) };
        (r, s)
    }

    /// Frees state `s`.
    pub fn free_state(&self, mut s: *mut c_void) {
        assert_eq!(unsafe { fmi3FreeFMUState(self.inst, &mut s) }, OK);
    }
}

impl Drop for Master {
    fn drop(&mut self) {
        unsafe { fmi3FreeInstance(self.inst) };
    }
}
