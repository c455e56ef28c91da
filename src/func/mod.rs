//! RADIANCE function files (.cal): parsing, name resolution and thread-safe evaluation.
//!
//! * [`parser`]: the language (definitions `x = e;`, constants `x : e;`, functions
//!   `f(a,b) = e;`, `$N` channels, nested `{}` comments) into an [`ast`].
//! * [`program`]: a [`ProgramBuilder`] loads files and strings into contexts, then builds
//!   an immutable [`FuncProgram`] (names resolved into slots, non-terminating definitions
//!   rejected, constants folded); [`Handle`]s name what to evaluate.
//! * [`eval`]: a per-thread [`Evaluator`] over a shared program, with an [`Env`] giving
//!   channels and host values.
//! * [`library`], [`noise`]: the built-in functions.
//! * [`bsdf_frame`]: RADIANCE 6's `Idx Idy Idz`, `Ldx() Ldy() Ldz()` for the programmable
//!   materials.
//! * [`ray`]: the renderer's ray variables, `arg(n)`, modifier transforms and our
//!   `lib/rayinit.cal`; [`data`]: RADIANCE data files; [`path`]: the RAYPATH search.
//!
//! Typical use by a pattern:
//! ```
//! use radphoton::func::{ray, Evaluator};
//! let mut b = ray::renderer_builder();
//! let ctx = b.context("mypattern");
//! b.add_source("mypattern.cal", "stripe = if(frac(Px/A1) - .5, 1, 0);", ctx).unwrap();
//! let prog = b.build().unwrap();
//! let h = prog.name_or_expression("stripe", ctx, "brightfunc stripes").unwrap();
//! let xf = ray::FuncTransform::from_xform_args(&["-s", "2"]).unwrap();
//! let hit = ray::RayVars { point: glam::DVec3::new(1.5, 0.0, 0.0), ..Default::default() };
//! let mut ev = Evaluator::new(&prog);
//! let env = ray::RayEnv { ray: &hit, xf: &xf, args: &[1.0] };
//! // Px in function space is 1.5 / 2 = 0.75: frac(0.75) - .5 > 0.
//! assert_eq!(ev.eval(&h, &env).unwrap(), 1.0);
//! ```

pub mod ast;
pub mod bsdf_frame;
pub mod data;
pub mod error;
pub mod eval;
pub mod library;
pub mod noise;
pub mod parser;
pub mod path;
pub mod program;
pub mod ray;

pub use data::DataFile;
pub use error::{EvalError, LoadError, SourceLoc};
pub use eval::{Env, Evaluator, NoInput};
pub use program::{ContextId, FuncProgram, Handle, HostId, ProgramBuilder};

#[cfg(test)]
mod tests;
