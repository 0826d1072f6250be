//! A small safe binding to IPOPT's C interface (`IpStdCInterface.h`, IPOPT 3.11 and later).
//!
//! The only unsafe code of the crate lives here: the `extern "C"` declarations, the callbacks
//! IPOPT calls (which turn its raw pointers back into slices of the lengths it declares) and the
//! problem handle's lifetime. Everything else talks to [`solve`] with a [`Problem`] and slices.
//! A panic inside a callback is caught and reported to IPOPT as a failed evaluation (unwinding
//! into C would abort the process), then re-raised once IPOPT has returned.
#![allow(unsafe_code)]

use std::ffi::{c_char, c_int, c_void, CString};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::Mutex;

type Index = c_int;
type Number = f64;
type Bool = c_int;
const TRUE: Bool = 1;
const FALSE: Bool = 0;

#[repr(C)]
struct IpoptProblemInfo {
    _opaque: [u8; 0],
}

type Handle = *mut IpoptProblemInfo;
type EvalF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalGradF = extern "C" fn(Index, *mut Number, Bool, *mut Number, *mut c_void) -> Bool;
type EvalG = extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, *mut c_void) -> Bool;
type EvalJacG =
    extern "C" fn(Index, *mut Number, Bool, Index, Index, *mut Index, *mut Index, *mut Number, *mut c_void) -> Bool;
type EvalH = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    *mut c_void,
) -> Bool;
type Intermediate = extern "C" fn(
    Index,
    Index,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Index,
    *mut c_void,
) -> Bool;

extern "C" {
    fn CreateIpoptProblem(
        n: Index,
        x_l: *mut Number,
        x_u: *mut Number,
        m: Index,
        g_l: *mut Number,
        g_u: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: EvalF,
        eval_g: EvalG,
        eval_grad_f: EvalGradF,
        eval_jac_g: EvalJacG,
        eval_h: EvalH,
    ) -> Handle;
    fn FreeIpoptProblem(problem: Handle);
    fn AddIpoptStrOption(problem: Handle, keyword: *mut c_char, val: *mut c_char) -> Bool;
    fn AddIpoptNumOption(problem: Handle, keyword: *mut c_char, val: Number) -> Bool;
    fn AddIpoptIntOption(problem: Handle, keyword: *mut c_char, val: c_int) -> Bool;
    fn SetIntermediateCallback(problem: Handle, cb: Intermediate) -> Bool;
    fn IpoptSolve(
        problem: Handle,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_l: *mut Number,
        mult_x_u: *mut Number,
        user_data: *mut c_void,
    ) -> c_int;
}

/// The NLP as IPOPT sees it: min f(x) s.t. g_lo ≤ g(x) ≤ g_hi, x_lo ≤ x ≤ x_hi, with the
/// sparsity of the constraint Jacobian (and of the Lagrangian's Hessian, if given) fixed in
/// advance.
pub trait Problem {
    /// f(x), or `None` when it cannot be evaluated there.
    fn objective(&mut self, x: &[f64]) -> Option<f64>;
    /// ∇f(x) into `out`; false when it cannot be evaluated.
    fn gradient(&mut self, x: &[f64], out: &mut [f64]) -> bool;
    /// g(x) into `out`; false when it cannot be evaluated.
    fn constraints(&mut self, x: &[f64], out: &mut [f64]) -> bool;
    /// The Jacobian's values, in the order of [`Definition::jacobian`], into `out`.
    fn jacobian(&mut self, x: &[f64], out: &mut [f64]) -> bool;
    /// The values of ∇²(σ f + λᵀ g), in the order of [`Definition::hessian`], into `out`.
    fn hessian(&mut self, x: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) -> bool;
    /// Called once per iteration; returning false stops IPOPT (status `User_Requested_Stop`).
    fn iteration(&mut self, info: &IterationInfo) -> bool;
}

/// What IPOPT reports at the end of each iteration.
#[derive(Debug, Clone, Copy)]
pub struct IterationInfo {
    /// Iteration number (0 is the starting point).
    pub iteration: i32,
    /// f at the iterate (of the original problem).
    pub objective: f64,
    /// Primal infeasibility.
    pub inf_pr: f64,
    /// Dual infeasibility.
    pub inf_du: f64,
    /// True in the restoration phase.
    pub restoration: bool,
}

/// Bounds and Jacobian structure.
pub struct Definition<'a> {
    /// Variable bounds (±∞ allowed).
    pub x_lo: &'a [f64],
    /// See `x_lo`.
    pub x_hi: &'a [f64],
    /// Constraint bounds (equal for equalities).
    pub g_lo: &'a [f64],
    /// See `g_lo`.
    pub g_hi: &'a [f64],
    /// The Jacobian's entries as (row, column), 0-based.
    pub jacobian: &'a [(usize, usize)],
    /// The Hessian's entries as (row, column), 0-based, one triangle (each symmetric pair
    /// once); `None` lets IPOPT approximate it by limited-memory BFGS.
    pub hessian: Option<&'a [(usize, usize)]>,
}

/// An IPOPT option value.
#[derive(Debug, Clone, Copy)]
pub enum OptionValue<'a> {
    /// A string option (e.g. `hessian_approximation`).
    Str(&'a str),
    /// A numeric option (e.g. `tol`).
    Num(f64),
    /// An integer option (e.g. `max_iter`).
    Int(i32),
}

/// IPOPT's `ApplicationReturnStatus`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReturnStatus(pub i32);

impl ReturnStatus {
    /// `Solve_Succeeded`.
    pub const SUCCEEDED: ReturnStatus = ReturnStatus(0);
    /// `Solved_To_Acceptable_Level`.
    pub const ACCEPTABLE: ReturnStatus = ReturnStatus(1);
    /// `Infeasible_Problem_Detected`.
    pub const INFEASIBLE: ReturnStatus = ReturnStatus(2);
    /// `User_Requested_Stop`.
    pub const USER_STOP: ReturnStatus = ReturnStatus(5);
    /// `Maximum_Iterations_Exceeded`.
    pub const MAX_ITERATIONS: ReturnStatus = ReturnStatus(-1);
    /// `Maximum_CpuTime_Exceeded`.
    pub const MAX_CPU_TIME: ReturnStatus = ReturnStatus(-4);

    /// IPOPT's name for the status.
    pub fn name(self) -> &'static str {
        match self.0 {
            0 => "Solve_Succeeded",
            1 => "Solved_To_Acceptable_Level",
            2 => "Infeasible_Problem_Detected",
            3 => "Search_Direction_Becomes_Too_Small",
            4 => "Diverging_Iterates",
            5 => "User_Requested_Stop",
            6 => "Feasible_Point_Found",
            -1 => "Maximum_Iterations_Exceeded",
            -2 => "Restoration_Failed",
            -3 => "Error_In_Step_Computation",
            -4 => "Maximum_CpuTime_Exceeded",
            -10 => "Not_Enough_Degrees_Of_Freedom",
            -11 => "Invalid_Problem_Definition",
            -12 => "Invalid_Option",
            -13 => "Invalid_Number_Detected",
            -100 => "Unrecoverable_Exception",
            -101 => "NonIpopt_Exception_Thrown",
            -102 => "Insufficient_Memory",
            -199 => "Internal_Error",
            _ => "unknown status",
        }
    }
}

/// Why a solve could not be run at all.
#[derive(Debug, thiserror::Error)]
pub enum IpoptError {
    /// The problem's dimensions do not fit (lengths disagree or exceed IPOPT's `int`).
    #[error("IPOPT problem definition: {0}")]
    Definition(String),
    /// IPOPT rejected an option.
    #[error("IPOPT rejected the option {name} = {value}")]
    Option {
        /// The option's name.
        name: String,
        /// Its value, as given.
        value: String,
    },
    /// IPOPT could not work on the problem at all (a status from −10 down: not enough degrees
    /// of freedom, an invalid number in the problem, an internal error).
    #[error("IPOPT returned {name} ({code})")]
    Failed {
        /// IPOPT's name for the status.
        name: &'static str,
        /// The status code.
        code: i32,
    },
}

/// IPOPT with MUMPS keeps global state: solves are run one at a time, process-wide.
static SOLVE_LOCK: Mutex<()> = Mutex::new(());

struct Context<'a> {
    problem: &'a mut dyn Problem,
    jacobian: &'a [(usize, usize)],
    hessian: &'a [(usize, usize)],
    panic: Option<Box<dyn std::any::Any + Send>>,
}

/// Runs `f` on the context behind IPOPT's user-data pointer, turning a panic into `FALSE`.
fn with_context(user: *mut c_void, f: impl FnOnce(&mut Context) -> bool) -> Bool {
    // SAFETY: `user` is the `&mut Context` that `solve` passed to IpoptSolve, alive for the
    // whole call and reached by no one else meanwhile (IPOPT calls back on the solving thread).
    let ctx = unsafe { &mut *(user as *mut Context) };
    if ctx.panic.is_some() {
        return FALSE;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *ctx))) {
        Ok(true) => TRUE,
        Ok(false) => FALSE,
        Err(p) => {
            ctx.panic = Some(p);
            FALSE
        }
    }
}

/// The slice of `len` numbers at `ptr` (IPOPT's arrays are never aliased with ours).
///
/// # Safety
/// `ptr` must point to `len` initialized numbers valid for the returned lifetime.
unsafe fn numbers<'a>(ptr: *const Number, len: Index) -> &'a [f64] {
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts(ptr, len as usize) }
}

/// # Safety
/// As [`numbers`], for writing.
unsafe fn numbers_mut<'a>(ptr: *mut Number, len: Index) -> &'a mut [f64] {
    // SAFETY: guaranteed by the caller.
    unsafe { std::slice::from_raw_parts_mut(ptr, len as usize) }
}

/// Writes a sparsity structure into IPOPT's index arrays.
///
/// # Safety
/// `rows` and `cols` must each point to `nele` writable indices.
unsafe fn write_structure(
    rows: *mut Index,
    cols: *mut Index,
    nele: Index,
    entries: impl Iterator<Item = (usize, usize)>,
) {
    // SAFETY: guaranteed by the caller.
    let (r, c) = unsafe {
        (std::slice::from_raw_parts_mut(rows, nele as usize), std::slice::from_raw_parts_mut(cols, nele as usize))
    };
    for ((rk, ck), (row, col)) in r.iter_mut().zip(c.iter_mut()).zip(entries) {
        *rk = row as Index;
        *ck = col as Index;
    }
}

extern "C" fn eval_f(n: Index, x: *mut Number, _new: Bool, obj: *mut Number, user: *mut c_void) -> Bool {
    with_context(user, |ctx| {
        // SAFETY: IPOPT passes x of length n and one number at obj.
        let x = unsafe { numbers(x, n) };
        match ctx.problem.objective(x) {
            Some(v) => {
                // SAFETY: obj points to one writable number.
                unsafe { *obj = v };
                true
            }
            None => false,
        }
    })
}

extern "C" fn eval_grad_f(n: Index, x: *mut Number, _new: Bool, grad: *mut Number, user: *mut c_void) -> Bool {
    with_context(user, |ctx| {
        // SAFETY: x and grad both have length n.
        let (x, out) = unsafe { (numbers(x, n), numbers_mut(grad, n)) };
        ctx.problem.gradient(x, out)
    })
}

extern "C" fn eval_g(n: Index, x: *mut Number, _new: Bool, m: Index, g: *mut Number, user: *mut c_void) -> Bool {
    with_context(user, |ctx| {
        // SAFETY: x has length n, g length m.
        let (x, out) = unsafe { (numbers(x, n), numbers_mut(g, m)) };
        ctx.problem.constraints(x, out)
    })
}

extern "C" fn eval_jac_g(
    n: Index,
    x: *mut Number,
    _new: Bool,
    _m: Index,
    nele: Index,
    rows: *mut Index,
    cols: *mut Index,
    values: *mut Number,
    user: *mut c_void,
) -> Bool {
    with_context(user, |ctx| {
        if values.is_null() {
            // SAFETY: in structure mode IPOPT passes two writable index arrays of length nele.
            unsafe { write_structure(rows, cols, nele, ctx.jacobian.iter().copied()) };
            true
        } else {
            // SAFETY: in value mode x has length n and values length nele.
            let (x, out) = unsafe { (numbers(x, n), numbers_mut(values, nele)) };
            ctx.problem.jacobian(x, out)
        }
    })
}

extern "C" fn eval_h(
    n: Index,
    x: *mut Number,
    _new_x: Bool,
    sigma: Number,
    m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele: Index,
    rows: *mut Index,
    cols: *mut Index,
    values: *mut Number,
    user: *mut c_void,
) -> Bool {
    with_context(user, |ctx| {
        if values.is_null() {
            // IPOPT reads the lower triangle.
            let lower = ctx.hessian.iter().map(|&(r, c)| (r.max(c), r.min(c)));
            // SAFETY: in structure mode IPOPT passes two writable index arrays of length nele.
            unsafe { write_structure(rows, cols, nele, lower) };
            true
        } else {
            // SAFETY: in value mode x has length n, lambda length m, values length nele.
            let (x, l, out) = unsafe { (numbers(x, n), numbers(lambda, m), numbers_mut(values, nele)) };
            ctx.problem.hessian(x, sigma, l, out)
        }
    })
}

extern "C" fn intermediate(
    mode: Index,
    iter: Index,
    obj: Number,
    inf_pr: Number,
    inf_du: Number,
    _mu: Number,
    _d_norm: Number,
    _reg: Number,
    _alpha_du: Number,
    _alpha_pr: Number,
    _ls: Index,
    user: *mut c_void,
) -> Bool {
    with_context(user, |ctx| {
        ctx.problem.iteration(&IterationInfo {
            iteration: iter,
            objective: obj,
            inf_pr,
            inf_du,
            restoration: mode == 1,
        })
    })
}

/// Owns an IPOPT problem handle and frees it on every path out of [`solve`].
struct Owned(Handle);

impl Drop for Owned {
    fn drop(&mut self) {
        // SAFETY: the handle came from CreateIpoptProblem, is non-null, and is freed once.
        unsafe { FreeIpoptProblem(self.0) }
    }
}

fn c_string(s: &str) -> Result<CString, IpoptError> {
    CString::new(s).map_err(|_| IpoptError::Definition(format!("option text {s:?} contains a NUL byte")))
}

fn index(v: usize, what: &str) -> Result<Index, IpoptError> {
    Index::try_from(v).map_err(|_| IpoptError::Definition(format!("{what} = {v} exceeds IPOPT's index range")))
}

/// Solves `problem` from `x` (overwritten with IPOPT's final point) with the given options;
/// returns IPOPT's status and its final objective.
pub fn solve(
    def: &Definition,
    options: &[(&str, OptionValue)],
    problem: &mut dyn Problem,
    x: &mut [f64],
) -> Result<(ReturnStatus, f64), IpoptError> {
    let n = x.len();
    let m = def.g_lo.len();
    if def.x_lo.len() != n || def.x_hi.len() != n || def.g_hi.len() != m {
        return Err(IpoptError::Definition(format!(
            "{} variables with {}/{} bounds, {m}/{} constraint bounds",
            n,
            def.x_lo.len(),
            def.x_hi.len(),
            def.g_hi.len()
        )));
    }
    if let Some(&(r, c)) = def.jacobian.iter().find(|&&(r, c)| r >= m || c >= n) {
        return Err(IpoptError::Definition(format!("Jacobian entry ({r}, {c}) outside {m} × {n}")));
    }
    if let Some(&(r, c)) = def.hessian.unwrap_or(&[]).iter().find(|&&(r, c)| r >= n || c >= n) {
        return Err(IpoptError::Definition(format!("Hessian entry ({r}, {c}) outside {n} × {n}")));
    }
    let hessian = def.hessian.unwrap_or(&[]);
    let (ni, mi, nj) =
        (index(n, "variables")?, index(m, "constraints")?, index(def.jacobian.len(), "Jacobian entries")?);
    let nh = index(hessian.len(), "Hessian entries")?;
    // IPOPT copies the bounds; the copies are only for the `*mut` its C signature asks for.
    let (mut xl, mut xu, mut gl, mut gu) = (def.x_lo.to_vec(), def.x_hi.to_vec(), def.g_lo.to_vec(), def.g_hi.to_vec());
    let inf = |v: &mut Vec<f64>| v.iter_mut().for_each(|b| *b = b.clamp(-1e300, 1e300));
    for v in [&mut xl, &mut xu, &mut gl, &mut gu] {
        inf(v);
    }
    let _guard = SOLVE_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: the arrays have the lengths declared (n, n, m, m) and outlive the call, which
    // copies them; the callbacks match the C typedefs.
    let handle = unsafe {
        CreateIpoptProblem(
            ni,
            xl.as_mut_ptr(),
            xu.as_mut_ptr(),
            mi,
            gl.as_mut_ptr(),
            gu.as_mut_ptr(),
            nj,
            nh,
            0,
            eval_f,
            eval_g,
            eval_grad_f,
            eval_jac_g,
            eval_h,
        )
    };
    if handle.is_null() {
        return Err(IpoptError::Definition("CreateIpoptProblem returned no problem".into()));
    }
    let owned = Owned(handle);
    let approximation = [("hessian_approximation", OptionValue::Str("limited-memory"))];
    let own: &[(&str, OptionValue)] = if def.hessian.is_some() { &[] } else { &approximation };
    for &(name, value) in own.iter().chain(options) {
        let key = c_string(name)?;
        // SAFETY: the handle is live; IPOPT reads the NUL-terminated strings during the call only.
        let ok = unsafe {
            match value {
                OptionValue::Str(v) => {
                    let v = c_string(v)?;
                    AddIpoptStrOption(owned.0, key.as_ptr() as *mut c_char, v.as_ptr() as *mut c_char)
                }
                OptionValue::Num(v) => AddIpoptNumOption(owned.0, key.as_ptr() as *mut c_char, v),
                OptionValue::Int(v) => AddIpoptIntOption(owned.0, key.as_ptr() as *mut c_char, v),
            }
        };
        if ok == FALSE {
            return Err(IpoptError::Option { name: name.to_string(), value: format!("{value:?}") });
        }
    }
    // SAFETY: the handle is live and the callback matches the C typedef.
    unsafe { SetIntermediateCallback(owned.0, intermediate) };
    let mut ctx = Context { problem, jacobian: def.jacobian, hessian, panic: None };
    let mut obj = f64::NAN;
    // SAFETY: x has n entries; the null pointers are outputs IPOPT skips; the context outlives
    // the call and is only touched by the callbacks on this thread.
    let status = unsafe {
        IpoptSolve(
            owned.0,
            x.as_mut_ptr(),
            std::ptr::null_mut(),
            &mut obj,
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            &mut ctx as *mut Context as *mut c_void,
        )
    };
    drop(owned);
    if let Some(p) = ctx.panic.take() {
        resume_unwind(p);
    }
    Ok((ReturnStatus(status), obj))
}
