//! The function code of the programmable materials (`plasfunc` .. `transdata` in
//! `brdf.rs`, `BRTDfunc` in `brdf_brtd.rs`): their function file compiled once with the
//! renderer's ray variables, the extra variables these materials define (`NxP NyP NzP`,
//! `RdotP`, `CrP CgP CbP`) and RADIANCE 6's BSDF frame built on them (`Idx`, `Ldx()` ..,
//! [`crate::func::bsdf_frame`]), and the per-thread evaluation at a hit.
//!
//! A prepared hit ([`Shade`](super::Shade)) is `Copy` and must reach the compiled code
//! while the direct calculation evaluates it per light direction, so each compiled
//! [`BrdfCode`] lives for the rest of the process (`&'static`, leaked once per material at
//! world load: a few kilobytes per material). Evaluators are kept per thread
//! ([`with_evaluator`]), keyed by the code's address, which is never reused.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::DVec3;

use crate::func::data::DataFile;
use crate::func::ray::{renderer_builder, FuncTransform, RayEnv, RayVars};
use crate::func::{
    ContextId, Env, EvalError, Evaluator, FuncProgram, Handle, HostId, ProgramBuilder,
};

use super::color::Rgb;

/// The variables the BRDF materials add, in host-variable order.
const EXTRA_VARIABLES: [&str; 7] = ["NxP", "NyP", "NzP", "RdotP", "CrP", "CgP", "CbP"];

/// A compiled function file with the material's expressions in it.
#[derive(Debug)]
pub struct BrdfCode {
    pub prog: FuncProgram,
    pub ctx: ContextId,
    /// The material's real arguments (`arg(n)`).
    pub args: Vec<f64>,
    /// World to function coordinates (the string arguments' transform).
    pub xf: FuncTransform,
    /// `"plasfunc \"name\""`, for compute-error warnings.
    pub label: String,
}

/// Why a material's function or data file could not be used.
#[derive(Debug, thiserror::Error)]
pub enum CodeError {
    #[error("cannot find file \"{0}\" (searched the scene's RAYPATH and radphoton's lib/)")]
    NotFound(String),
    #[error("{0}")]
    Load(#[from] crate::func::LoadError),
    #[error("{0}")]
    Data(#[from] crate::func::data::DataError),
    #[error("{0}")]
    Transform(#[from] crate::func::ray::TransformError),
    #[error("cannot read {path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// Finds an auxiliary file: the scene's search directories first, then RAYPATH and lib/.
pub fn find_file(search: &[PathBuf], name: &str) -> Result<PathBuf, CodeError> {
    if !Path::new(name).is_absolute() {
        for d in search {
            let c = d.join(name);
            if c.is_file() {
                return Ok(c);
            }
        }
    }
    crate::func::path::find_file(name).ok_or_else(|| CodeError::NotFound(name.to_string()))
}

/// Loads a material's function file (`.` for none: the global context) into `b`, in the
/// context named after the file as RADIANCE names it; returns that context.
pub fn load_function_file(
    b: &mut ProgramBuilder,
    search: &[PathBuf],
    funcfile: &str,
) -> Result<ContextId, CodeError> {
    if funcfile == "." {
        return Ok(ContextId::GLOBAL);
    }
    let path = find_file(search, funcfile)?;
    let text = std::fs::read_to_string(&path).map_err(|source| CodeError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let ctx = b.context(&crate::func::path::context_name(funcfile));
    b.add_source(&path.display().to_string(), &text, ctx)?;
    Ok(ctx)
}

/// Loads a data file through the search path.
pub fn load_data(search: &[PathBuf], name: &str) -> Result<Arc<DataFile>, CodeError> {
    let path = find_file(search, name)?;
    Ok(Arc::new(DataFile::load(path)?))
}

impl BrdfCode {
    /// Compiles `funcfile` (`.` for none) with the renderer's definitions and the BRDF
    /// variables; `xf_from` is the first string argument that may start the transform.
    pub fn compile(
        search: &[PathBuf],
        funcfile: &str,
        strings: &[String],
        xf_from: usize,
        args: &[f64],
        label: String,
    ) -> Result<BrdfCode, CodeError> {
        let mut b = renderer_builder();
        for v in EXTRA_VARIABLES {
            b.host_variable(v);
        }
        crate::func::bsdf_frame::add_bsdf_frame(&mut b)?;
        let ctx = load_function_file(&mut b, search, funcfile)?;
        let prog = b.build()?;
        Ok(BrdfCode {
            prog,
            ctx,
            args: args.to_vec(),
            xf: FuncTransform::from_modifier_args(strings, xf_from)?,
            label,
        })
    }

    /// A handle for a string argument: a name defined in the file, or an expression.
    pub fn handle(&self, text: &str) -> Result<Handle, CodeError> {
        // A defined name that uses something undefined says so (rather than failing
        // again as an expression).
        if let Err(e @ crate::func::LoadError::Undefined { .. }) = self.prog.lookup(text, self.ctx)
        {
            return Err(e.into());
        }
        Ok(self.prog.name_or_expression(text, self.ctx, &self.label)?)
    }

    /// Compiled for the rest of the process (see the module docs).
    pub fn leak(self) -> &'static BrdfCode {
        Box::leak(Box::new(self))
    }

    /// A light direction (world, unit) in function coordinates, as the functions see it.
    pub fn local_direction(&self, dir: DVec3) -> DVec3 {
        self.xf.to_local.matrix3 * dir / self.xf.scale
    }
}

/// What the functions see at one hit: the ray variables and the BRDF variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HitVars {
    pub ray: RayVars,
    /// NxP NyP NzP (function coordinates), RdotP, CrP CgP CbP.
    pub extra: [f64; 7],
}

impl HitVars {
    /// The variables for `ray`, with the perturbed normal `pnorm` (world), its cosine
    /// with the reversed ray `pdot`, and the material colour.
    pub fn new(code: &BrdfCode, ray: RayVars, pnorm: DVec3, pdot: f64, color: Rgb) -> HitVars {
        let n = code.local_direction(pnorm);
        HitVars {
            ray,
            extra: [
                n.x,
                n.y,
                n.z,
                pdot.clamp(-1.0, 1.0),
                color.r,
                color.g,
                color.b,
            ],
        }
    }
}

struct BrdfEnv<'a> {
    ray: RayEnv<'a>,
    extra: &'a [f64; 7],
}

impl Env for BrdfEnv<'_> {
    fn channel(&self, n: u32) -> Result<f64, EvalError> {
        self.ray.channel(n)
    }

    fn variable(&self, id: HostId) -> Result<f64, EvalError> {
        self.extra
            .get(id.0 as usize)
            .copied()
            .ok_or_else(|| EvalError::Host(format!("unknown host variable {}", id.0)))
    }

    fn function(&self, id: HostId, args: &[f64]) -> Result<f64, EvalError> {
        self.ray.function(id, args)
    }
}

/// One evaluation point: a hit, on one thread's evaluator for the code.
pub struct Point<'e> {
    ev: &'e mut Evaluator<'static>,
    code: &'static BrdfCode,
    vars: &'e HitVars,
}

impl Point<'_> {
    /// The value of an expression or variable (finite, else a compute error).
    pub fn value(&mut self, h: &Handle) -> Result<f64, EvalError> {
        let env = env(self.code, self.vars);
        finite(self.ev.value(h, &env)?)
    }

    /// A function called with `args` (a variable ignores them).
    pub fn call(&mut self, h: &Handle, args: &[f64]) -> Result<f64, EvalError> {
        let env = env(self.code, self.vars);
        finite(self.ev.call(h, args, &env)?)
    }
}

fn env<'a>(code: &'a BrdfCode, vars: &'a HitVars) -> BrdfEnv<'a> {
    BrdfEnv {
        ray: RayEnv {
            ray: &vars.ray,
            xf: &code.xf,
            args: &code.args,
        },
        extra: &vars.extra,
    }
}

fn finite(v: f64) -> Result<f64, EvalError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(EvalError::Host("value not finite".to_string()))
    }
}

thread_local! {
    /// This thread's evaluators, by the address of the code they evaluate.
    static EVALUATORS: RefCell<Vec<(usize, Evaluator<'static>)>> = const { RefCell::new(Vec::new()) };
}

/// Runs `f` at the hit `vars` on this thread's evaluator for `code` (a new evaluation
/// point: variables computed for an earlier hit are forgotten).
pub fn with_evaluator<R>(
    code: &'static BrdfCode,
    vars: &HitVars,
    f: impl FnOnce(&mut Point<'_>) -> R,
) -> R {
    let key = code as *const BrdfCode as usize;
    // Taken out while in use, so a nested evaluation (none is expected) gets its own.
    let taken = EVALUATORS.with(|e| {
        let mut e = e.borrow_mut();
        e.iter()
            .position(|(k, _)| *k == key)
            .map(|i| e.swap_remove(i).1)
    });
    let mut ev = taken.unwrap_or_else(|| Evaluator::new(&code.prog));
    ev.begin();
    let out = f(&mut Point {
        ev: &mut ev,
        code,
        vars,
    });
    EVALUATORS.with(|e| e.borrow_mut().push((key, ev)));
    out
}

/// Compute errors met while shading (RADIANCE warns "compute error" and goes on without
/// the failing term); counted per process, the first message kept.
pub mod errors {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::OnceLock;

    static COUNT: AtomicU64 = AtomicU64::new(0);
    static FIRST: OnceLock<String> = OnceLock::new();

    pub fn record(label: &str, e: &dyn std::fmt::Display) {
        COUNT.fetch_add(1, Ordering::Relaxed);
        let _ = FIRST.set(format!("{label}: compute error: {e}"));
    }

    /// How many evaluations failed so far, and the first failure.
    pub fn summary() -> (u64, Option<&'static str>) {
        (
            COUNT.load(Ordering::Relaxed),
            FIRST.get().map(|s| s.as_str()),
        )
    }
}
