//! RADIANCE 6's BSDF-frame names for the programmable materials (`plasfunc` .. `BRTDfunc`,
//! `WGMDfunc`): a local frame at the hit whose z axis is the perturbed normal `NxP NyP
//! NzP` (turned toward the ray), whose y axis is `Up x N` normalised and x axis `N x
//! (Up x N)`, where the up vector is the material's last three real arguments
//! (`arg(AC-2) arg(AC-1) arg(AC)`, unnormalised). In it:
//!
//! * `Ldx(dx,dy,dz) Ldy(..) Ldz(..)`: a world-space (function-coordinate) direction in the
//!   local frame;
//! * `Idx Idy Idz`: the direction back toward the ray's origin (`-D`) in the local frame
//!   (`Idz` is `RdotP`).
//!
//! RADIANCE defines them in its `rayinit.cal`; ours are written out here and added to
//! the global context of every programmable material's program only (patterns do not
//! define `NxP` .. `RdotP`). The helper names carry the context mark (`` ` ``) so they
//! cannot clash with a scene's own names. As in RADIANCE, they are evaluated lazily: a
//! material whose function never uses them needs no up vector.

use super::program::ProgramBuilder;
use super::{ContextId, LoadError};

/// The definitions, in the function language.
pub const BSDF_FRAME: &str = "\
{ y axis: Up x N, normalised; x axis: N x y }
upx`bsdf = arg(AC-2); upy`bsdf = arg(AC-1); upz`bsdf = arg(AC);
yux`bsdf = upy`bsdf*NzP - upz`bsdf*NyP;
yuy`bsdf = upz`bsdf*NxP - upx`bsdf*NzP;
yuz`bsdf = upx`bsdf*NyP - upy`bsdf*NxP;
ylen`bsdf = sqrt(yux`bsdf*yux`bsdf + yuy`bsdf*yuy`bsdf + yuz`bsdf*yuz`bsdf);
yx`bsdf = yux`bsdf/ylen`bsdf; yy`bsdf = yuy`bsdf/ylen`bsdf; yz`bsdf = yuz`bsdf/ylen`bsdf;
xx`bsdf = NyP*yz`bsdf - NzP*yy`bsdf;
xy`bsdf = NzP*yx`bsdf - NxP*yz`bsdf;
xz`bsdf = NxP*yy`bsdf - NyP*yx`bsdf;
Ldx(dx,dy,dz) = dx*xx`bsdf + dy*xy`bsdf + dz*xz`bsdf;
Ldy(dx,dy,dz) = dx*yx`bsdf + dy*yy`bsdf + dz*yz`bsdf;
Ldz(dx,dy,dz) = dx*NxP + dy*NyP + dz*NzP;
Idx = Ldx(-Dx,-Dy,-Dz);
Idy = Ldy(-Dx,-Dy,-Dz);
Idz = RdotP;
";

/// Adds the BSDF-frame names to `b`'s global context. `b` must already define `arg`,
/// `AC`, the ray variables and `NxP NyP NzP RdotP` (the programmable materials' builder).
pub fn add_bsdf_frame(b: &mut ProgramBuilder) -> Result<(), LoadError> {
    b.add_source("(BSDF frame)", BSDF_FRAME, ContextId::GLOBAL)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::func::ray::{renderer_builder, FuncTransform, RayEnv, RayVars};
    use crate::func::{Env, EvalError, Evaluator, HostId};
    use glam::DVec3;

    /// Ray variables plus the four BRDF host variables, in definition order.
    struct FrameEnv<'a> {
        ray: RayEnv<'a>,
        extra: [f64; 4],
    }

    impl Env for FrameEnv<'_> {
        fn channel(&self, n: u32) -> Result<f64, EvalError> {
            self.ray.channel(n)
        }
        fn variable(&self, id: HostId) -> Result<f64, EvalError> {
            Ok(self.extra[id.0 as usize])
        }
        fn function(&self, id: HostId, args: &[f64]) -> Result<f64, EvalError> {
            self.ray.function(id, args)
        }
    }

    fn program() -> crate::func::FuncProgram {
        let mut b = renderer_builder();
        for v in ["NxP", "NyP", "NzP", "RdotP"] {
            b.host_variable(v);
        }
        add_bsdf_frame(&mut b).unwrap();
        b.build().unwrap()
    }

    /// Hand values: normal +z, up +y, so the frame's y axis is y x z = +x and its x axis
    /// z x x = +y; a ray travelling along (0.6, 0, -0.8) comes from (-0.6, 0, 0.8), which
    /// is (0, -0.6, 0.8) locally. Exact arithmetic on these numbers, so 1e-12.
    #[test]
    fn frame_of_a_known_up_vector() {
        let prog = program();
        let dir = DVec3::new(0.6, 0.0, -0.8);
        let ray = RayVars {
            dir,
            normal: DVec3::Z,
            rdot: 0.8,
            ..Default::default()
        };
        let xf = FuncTransform::IDENTITY;
        let args = [0.5, 0.5, 0.0, 1.0, 0.0];
        let env = FrameEnv {
            ray: RayEnv {
                ray: &ray,
                xf: &xf,
                args: &args,
            },
            extra: [0.0, 0.0, 1.0, 0.8],
        };
        let g = crate::func::ContextId::GLOBAL;
        let mut ev = Evaluator::new(&prog);
        let mut value = |text: &str| {
            let h = prog.name_or_expression(text, g, "test").unwrap();
            ev.eval(&h, &env).unwrap()
        };
        let near = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(near(value("Idx"), 0.0));
        assert!(near(value("Idy"), -0.6));
        assert!(near(value("Idz"), 0.8));
        // World x is the local y axis, world y the local x axis, world z the normal.
        assert!(near(value("Ldx(1,0,0)"), 0.0) && near(value("Ldy(1,0,0)"), 1.0));
        assert!(near(value("Ldx(0,1,0)"), 1.0) && near(value("Ldy(0,1,0)"), 0.0));
        assert!(near(value("Ldz(0.3,0.4,0.5)"), 0.5));
        // The up vector is unnormalised: (0 3 0) gives the same frame.
        let args3 = [0.0, 3.0, 0.0];
        let env3 = FrameEnv {
            ray: RayEnv {
                ray: &ray,
                xf: &xf,
                args: &args3,
            },
            extra: env.extra,
        };
        let h = prog.name_or_expression("Ldx(0,1,0)", g, "test").unwrap();
        let mut ev3 = Evaluator::new(&prog);
        assert!(near(ev3.eval(&h, &env3).unwrap(), 1.0));
    }

    /// A tilted normal: the frame stays orthonormal and Ldz is the cosine with N.
    #[test]
    fn frame_is_orthonormal_for_a_tilted_normal() {
        let prog = program();
        let n = DVec3::new(0.3, -0.2, 0.9).normalize();
        let ray = RayVars {
            dir: -n,
            normal: n,
            rdot: 1.0,
            ..Default::default()
        };
        let xf = FuncTransform::IDENTITY;
        let args = [0.0, 0.0, 1.0];
        let env = FrameEnv {
            ray: RayEnv {
                ray: &ray,
                xf: &xf,
                args: &args,
            },
            extra: [n.x, n.y, n.z, 1.0],
        };
        let g = crate::func::ContextId::GLOBAL;
        let mut ev = Evaluator::new(&prog);
        let mut local = |d: DVec3| {
            let mut out = [0.0; 3];
            for (o, f) in out.iter_mut().zip(["Ldx", "Ldy", "Ldz"]) {
                let text = format!("{f}({},{},{})", d.x, d.y, d.z);
                let h = prog.name_or_expression(&text, g, "test").unwrap();
                *o = ev.eval(&h, &env).unwrap();
            }
            DVec3::from_array(out)
        };
        let (a, b, c) = (local(DVec3::X), local(DVec3::Y), local(DVec3::Z));
        // The rows of an orthonormal matrix are orthonormal too.
        for (u, v) in [(a, b), (b, c), (a, c)] {
            assert!(u.dot(v).abs() < 1e-12);
        }
        for u in [a, b, c] {
            assert!((u.length() - 1.0).abs() < 1e-12);
        }
        assert!((local(n).z - 1.0).abs() < 1e-12);
    }
}
