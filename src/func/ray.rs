//! The renderer's side of the function language: RADIANCE's ray variables (`Dx` .. `Lv`,
//! through channels `$1` .. `$27` as RADIANCE defines them), the modifier's real
//! arguments (`arg(n)`), the transform of the modifier chain, and a builder preloaded
//! with our standard definitions (`lib/rayinit.cal`).

use glam::{DAffine3, DVec3};

use super::error::EvalError;
use super::eval::Env;
use super::program::{HostId, ProgramBuilder};

/// The ray-variable definitions the renderer puts in the global context, in RADIANCE's
/// channel order.
const RAY_PRELUDE: &str = "\
Dx = $1; Dy = $2; Dz = $3;
Nx = $4; Ny = $5; Nz = $6;
Px = $7; Py = $8; Pz = $9;
T = $10; Rdot = $11; S = $12;
Tx = $13; Ty = $14; Tz = $15;
Ix = $16; Iy = $17; Iz = $18;
Jx = $19; Jy = $20; Jz = $21;
Kx = $22; Ky = $23; Kz = $24;
Ts = $25; Lu = $26; Lv = $27;
";

/// Our standard definitions, the equivalent of RADIANCE's rayinit.cal.
pub const RAYINIT: &str = include_str!("../../lib/rayinit.cal");

/// The id of the `arg(n)` host function in builders from [`renderer_builder`].
pub const ARG_FUNCTION: HostId = HostId(0);

/// A builder for scene function files: ray variables, `arg(n)` and rayinit loaded.
pub fn renderer_builder() -> ProgramBuilder {
    let mut b = ProgramBuilder::new();
    let arg = b.host_function("arg", 1);
    debug_assert_eq!(arg, ARG_FUNCTION);
    b.add_source("(ray variables)", RAY_PRELUDE, super::ContextId::GLOBAL)
        .expect("the ray prelude parses");
    b.add_source("rayinit.cal", RAYINIT, super::ContextId::GLOBAL)
        .expect("the shipped rayinit.cal parses");
    b
}

/// What the renderer knows about the ray at a surface, in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayVars {
    /// Ray direction (unit).
    pub dir: DVec3,
    /// Surface normal at the hit, facing as RADIANCE's `ron` (possibly flipped).
    pub normal: DVec3,
    /// Intersection point.
    pub point: DVec3,
    /// Distance from the ray's start at the eye (RADIANCE's raydist PRIMARY).
    pub dist: f64,
    /// Single-ray distance, including shadow-ray segments (`Ts`).
    pub shadow_dist: f64,
    /// Cosine between ray and normal (-D.N).
    pub rdot: f64,
    /// Local surface (u, v) coordinates (meshes).
    pub uv: [f64; 2],
}

impl Default for RayVars {
    fn default() -> Self {
        RayVars {
            dir: DVec3::Z,
            normal: DVec3::Z,
            point: DVec3::ZERO,
            dist: 0.0,
            shadow_dist: 0.0,
            rdot: 0.0,
            uv: [0.0; 2],
        }
    }
}

/// The transform from world to function coordinates of a modifier (the inverse of its
/// `-t -rx -s ...` arguments, composed with any instance's), with its scale factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FuncTransform {
    pub to_local: DAffine3,
    /// World-to-local length scale (RADIANCE's `sca` of the inverse transform).
    pub scale: f64,
}

/// A transform argument that could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("bad transform at \"{word}\": {message}")]
pub struct TransformError {
    pub word: String,
    pub message: String,
}

impl Default for FuncTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl FuncTransform {
    pub const IDENTITY: FuncTransform = FuncTransform {
        to_local: DAffine3::IDENTITY,
        scale: 1.0,
    };

    /// From xform-style arguments of a modifier (`-t x y z`, `-rx|-ry|-rz deg`, `-s f`,
    /// `-mx|-my|-mz`, `-i n` repeats), read by the one transform parser of
    /// [`crate::transform`]; the result maps world to local.
    pub fn from_xform_args<S: AsRef<str>>(args: &[S]) -> Result<FuncTransform, TransformError> {
        use crate::transform::{Transform, TransformError as StepError};
        let xf = Transform::from_args(args).map_err(|e| TransformError {
            word: match &e {
                StepError::MissingValue { option, .. } | StepError::BadNumber { option, .. } => {
                    option.clone()
                }
                StepError::ZeroScale => "-s".to_string(),
                StepError::UnknownOption(w) => w.clone(),
            },
            message: e.to_string(),
        })?;
        Ok(FuncTransform {
            to_local: DAffine3::from_mat4(xf.inverse),
            scale: 1.0 / xf.scale,
        })
    }

    /// The transform of a modifier's string arguments, RADIANCE-style: it starts at the
    /// first argument from `start` on (i.e. after the function file and expressions)
    /// that begins with `-`; none means identity.
    pub fn from_modifier_args<S: AsRef<str>>(
        args: &[S],
        start: usize,
    ) -> Result<FuncTransform, TransformError> {
        match args
            .iter()
            .skip(start)
            .position(|a| a.as_ref().starts_with('-'))
        {
            Some(i) => Self::from_xform_args(&args[start + i..]),
            None => Ok(Self::IDENTITY),
        }
    }

    /// This transform applied after `first` (e.g. an instance's world-to-object transform
    /// followed by the modifier's object-to-function transform).
    pub fn after(&self, first: &FuncTransform) -> FuncTransform {
        FuncTransform {
            to_local: self.to_local * first.to_local,
            scale: self.scale * first.scale,
        }
    }
}

/// The environment of one evaluation at a ray hit.
pub struct RayEnv<'a> {
    pub ray: &'a RayVars,
    pub xf: &'a FuncTransform,
    /// The modifier's real arguments (`arg(1)` is `args[0]`).
    pub args: &'a [f64],
}

impl Env for RayEnv<'_> {
    fn channel(&self, n: u32) -> Result<f64, EvalError> {
        let m = &self.xf.to_local.matrix3;
        let s = self.xf.scale;
        let r = self.ray;
        let k = n as usize;
        Ok(match n {
            1..=3 => (*m * r.dir)[k - 1] / s,
            4..=6 => (*m * r.normal)[k - 4] / s,
            7..=9 => self.xf.to_local.transform_point3(r.point)[k - 7],
            10 => r.dist * s,
            11 => r.rdot.clamp(-1.0, 1.0),
            12 => s,
            13..=15 => self.xf.to_local.translation[k - 13],
            16..=18 => m.x_axis[k - 16] / s,
            19..=21 => m.y_axis[k - 19] / s,
            22..=24 => m.z_axis[k - 22] / s,
            25 => r.shadow_dist * s,
            26 | 27 => r.uv[k - 26],
            _ => return Err(EvalError::Host(format!("illegal channel number ${n}"))),
        })
    }

    fn function(&self, id: HostId, args: &[f64]) -> Result<f64, EvalError> {
        if id != ARG_FUNCTION {
            return Err(EvalError::Host(format!("unknown host function {}", id.0)));
        }
        let n = (args[0] + 0.5) as i64;
        if n < 1 {
            return Ok(self.args.len() as f64);
        }
        self.args
            .get(n as usize - 1)
            .copied()
            .ok_or_else(|| EvalError::Host(format!("missing real argument {n}")))
    }
}
