//! RADIANCE's light-redirecting materials `prism1` and `prism2` (its `m_direct.c`): a
//! surface that sends each ray on in one (prism1) or two (prism2) new directions given by
//! functions, each with a coefficient.
//!
//! Arguments: `5+ coef1 dx1 dy1 dz1 funcfile [transform]` (prism1) or `9+ coef1 dx1 dy1
//! dz1 coef2 dx2 dy2 dz2 funcfile [transform]` (prism2), no integers, any reals (`A1 ..`).
//! Each of `coef dx dy dz` is a name defined in the function file or an expression.
//!
//! Semantics, as RADIANCE:
//! * A ray that is not a shadow ray (view, specular, ambient) is replaced by one ray per
//!   direction, `(dx, dy, dz)` (function coordinates, mapped back through the transform),
//!   weighted by `coef`; a coefficient at or below `FTINY` drops that ray. The functions see
//!   the ray variables of the hit (`Dx` .. is the incoming ray) and `DxA DyA DzA`, the
//!   direction toward the source a shadow ray is relayed to (zero for other rays).
//! * A shadow ray aimed at an ordinary light source is blocked; only shadow rays toward the
//!   surface's own virtual sources pass, redirected (the relay code in
//!   [`crate::source::r#virtual`] and `render/relay.rs`).
//! * Virtual sources: each direction projects every light source through the surface's
//!   plane with RADIANCE's shear ([`Prism::projection`]), evaluated once at the centre of
//!   the surface for light arriving from the source.
//! * The photon map does not support these materials: RADIANCE's mkpmap stops with
//!   "unexpected object call" when a photon meets one; our material check refuses them
//!   before tracing ([`crate::photon::check`]).
//!
//! Not supported: the instance transform is not applied to function coordinates (functions
//! see world coordinates inside instances, as the BRDF materials here).

use std::path::PathBuf;

use glam::{DAffine3, DMat3, DVec3};

use super::args::ArgCheck;
use super::brdf::{code_error, label, name_error};
use super::brdf_program::{
    errors, load_function_file, with_evaluator, BrdfCode, CodeError, HitVars,
};
use super::frame::FTINY;
use super::scatter::{Medium, SpawnKind, SpecularRay};
use super::MaterialError;
use crate::func::ray::{renderer_builder, FuncTransform, RayVars};
use crate::func::Handle;
use crate::scene::{PrimType, Primitive};

/// The variables these materials add (host-variable order): the relayed source direction.
const SOURCE_DIRECTION: [&str; 3] = ["DxA", "DyA", "DzA"];

/// The compiled functions of one prism material.
#[derive(Debug)]
pub struct PrismCode {
    /// The function file with `DxA DyA DzA` as host variables 0..2 (evaluated through the
    /// BRDF materials' per-thread evaluators, whose first extra variables they are).
    pub code: BrdfCode,
    /// `coef dx dy dz` per direction.
    pub directions: Vec<[Handle; 4]>,
}

/// A parsed `prism1` or `prism2`.
#[derive(Clone, Copy, Debug)]
pub struct Prism {
    pub kind: PrimType,
    pub compiled: &'static PrismCode,
}

impl PartialEq for Prism {
    fn eq(&self, other: &Prism) -> bool {
        self.kind == other.kind && std::ptr::eq(self.compiled, other.compiled)
    }
}

/// One redirected ray: its coefficient and unit world direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Redirection {
    pub coef: f64,
    pub dir: DVec3,
}

/// A hit on a prism prepared for a ray that is not a shadow ray: the rays it becomes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrismShade {
    pub rays: [Option<SpecularRay>; 2],
}

impl PrismShade {
    pub fn specular_rays(&self) -> Vec<SpecularRay> {
        self.rays.iter().flatten().copied().collect()
    }
}

impl Prism {
    /// Parses a prism1 or prism2, loading its function file through `search` (then RAYPATH
    /// and radphoton's lib/).
    pub fn parse(prim: &Primitive, search: &[PathBuf]) -> Result<Prism, MaterialError> {
        let (n, expected) = match prim.kind {
            PrimType::Prism1 => (
                1,
                "5+ strings: coef1 dx1 dy1 dz1 funcfile [transform]; 0 ints; any reals",
            ),
            _ => (
                2,
                "9+ strings: coef1 dx1 dy1 dz1 coef2 dx2 dy2 dz2 funcfile [transform]; 0 ints; any reals",
            ),
        };
        let check = ArgCheck::new(prim, expected);
        let strings = check.strings(4 * n + 1, usize::MAX)?;
        check.no_ints()?;
        let reals = check.reals(&[prim.args.reals.len()])?;
        let code =
            compile(search, strings, 4 * n, reals, label(prim)).map_err(|e| code_error(prim, e))?;
        let mut directions = Vec::with_capacity(n);
        for k in 0..n {
            let h = |i: usize| code.handle(&strings[4 * k + i]);
            let d = [h(0), h(1), h(2), h(3)];
            let [a, b, c, e] = d;
            let map = |r: Result<Handle, CodeError>| r.map_err(|e| name_error(prim, e));
            directions.push([map(a)?, map(b)?, map(c)?, map(e)?]);
        }
        Ok(Prism {
            kind: prim.kind,
            compiled: Box::leak(Box::new(PrismCode { code, directions })),
        })
    }

    /// How many directions (1 for prism1, 2 for prism2).
    pub fn direction_count(&self) -> usize {
        self.compiled.directions.len()
    }

    /// Direction `n` for a ray described by `ray` (world), with `toward` the unit world
    /// direction of the source a shadow ray is relayed to (zero for other rays). `None`
    /// when the coefficient is insignificant or the functions fail (a compute error is
    /// recorded, as RADIANCE warns).
    pub fn redirect(&self, n: usize, ray: &RayVars, toward: DVec3) -> Option<Redirection> {
        let c = self.compiled;
        let h = c.directions.get(n)?;
        let a = c.code.local_direction(toward);
        let vars = HitVars {
            ray: *ray,
            extra: [a.x, a.y, a.z, 0.0, 0.0, 0.0, 0.0],
        };
        let result: Result<Option<(f64, DVec3)>, crate::func::EvalError> =
            with_evaluator(&c.code, &vars, |p| {
                let coef = p.value(&h[0])?;
                if coef <= FTINY {
                    return Ok(None);
                }
                let local = DVec3::new(p.value(&h[1])?, p.value(&h[2])?, p.value(&h[3])?);
                Ok(Some((coef, local)))
            });
        match result {
            Ok(Some((coef, local))) => {
                let dir = self.world_direction(local).normalize_or_zero();
                if dir == DVec3::ZERO || !dir.is_finite() {
                    errors::record(&c.code.label, &"zero redirection direction");
                    return None;
                }
                Some(Redirection { coef, dir })
            }
            Ok(None) => None,
            Err(e) => {
                errors::record(&c.code.label, &e);
                None
            }
        }
    }

    /// The hit prepared for a ray that is not a shadow ray: one ray per direction.
    pub fn shade(&self, ray: &RayVars) -> PrismShade {
        let mut rays = [None, None];
        for (n, slot) in rays.iter_mut().enumerate().take(self.direction_count()) {
            *slot = self.redirect(n, ray, DVec3::ZERO).map(|r| SpecularRay {
                dir: r.dir,
                weight: super::Rgb::gray(r.coef),
                adjust: 1.0,
                kind: SpawnKind::Refracted,
                medium: Medium::Inherit,
            });
        }
        PrismShade { rays }
    }

    /// RADIANCE's projection of a source through direction `n` (its `dir_proj`): light
    /// travelling along `incoming` (unit) reaches the relay plane (unit `normal`, offset
    /// `offset`) at `centre`; the functions give the new direction there, and the returned
    /// affine map takes the source (points; directions through its linear part) to its
    /// virtual image. `None` when either direction parallels the plane or the coefficient
    /// is insignificant.
    pub fn projection(
        &self,
        n: usize,
        centre: DVec3,
        incoming: DVec3,
        normal: DVec3,
        offset: f64,
    ) -> Option<DAffine3> {
        let old_dot = incoming.dot(normal);
        if old_dot.abs() <= FTINY {
            return None;
        }
        let ray = RayVars {
            dir: incoming,
            normal,
            point: centre,
            dist: 0.0,
            shadow_dist: 0.0,
            rdot: -old_dot,
            uv: [0.0; 2],
        };
        let r = self.redirect(n, &ray, DVec3::ZERO)?;
        let new_dot = r.dir.dot(normal);
        if new_dot.abs() <= FTINY {
            return None;
        }
        // Shear along h by the height above the plane: a point at height z moves by z h,
        // which keeps heights and turns the incoming direction into the new one.
        let h = r.dir / new_dot - incoming / old_dot;
        let mut lin = DMat3::IDENTITY + outer(h, normal);
        let mut shift = -offset * h;
        if (new_dot > 0.0) != (old_dot > 0.0) {
            // Sent back to the source's side: mirrored through the plane as well.
            lin -= outer(normal, normal) * 2.0;
            shift += 2.0 * offset * normal;
        }
        Some(DAffine3::from_mat3_translation(lin, shift))
    }

    /// A function-coordinate direction in world coordinates.
    fn world_direction(&self, local: DVec3) -> DVec3 {
        let m = self.compiled.code.xf.to_local.matrix3;
        if m == DMat3::IDENTITY {
            local
        } else {
            m.inverse() * local
        }
    }
}

/// The matrix `a b^T` (so `(a b^T) p = a (b . p)`).
fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// Compiles the function file (`strings[file]`, `.` for none) with the renderer's
/// definitions and `DxA DyA DzA`; the transform starts after the file name.
fn compile(
    search: &[PathBuf],
    strings: &[String],
    file: usize,
    args: &[f64],
    label: String,
) -> Result<BrdfCode, CodeError> {
    let mut b = renderer_builder();
    for v in SOURCE_DIRECTION {
        b.host_variable(v);
    }
    let funcfile = &strings[file];
    let ctx = load_function_file(&mut b, search, funcfile)?;
    Ok(BrdfCode {
        prog: b.build()?,
        ctx,
        args: args.to_vec(),
        xf: FuncTransform::from_modifier_args(strings, file + 1)?,
        label,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_str, LoadOptions};

    fn prism(text: &str) -> Prism {
        let scene = load_str(text, "test", &LoadOptions::default()).expect("parses");
        let p = scene.prims.last().expect("one material");
        Prism::parse(p, &[]).expect("prism parses")
    }

    fn ray(dir: DVec3) -> RayVars {
        RayVars {
            dir,
            normal: DVec3::Z,
            rdot: -dir.z,
            ..RayVars::default()
        }
    }

    #[test]
    fn constant_directions_and_coefficients() {
        let p = prism("void prism2 p 9 0.6 0.5 0 -1 .3 0 0 -1 . 0 0");
        assert_eq!(p.direction_count(), 2);
        let r = ray(-DVec3::Z);
        let a = p.redirect(0, &r, DVec3::ZERO).expect("first");
        assert!((a.coef - 0.6).abs() < 1e-12);
        assert!((a.dir - DVec3::new(0.5, 0.0, -1.0).normalize()).length() < 1e-12);
        let b = p.redirect(1, &r, DVec3::ZERO).expect("second");
        assert!((b.coef - 0.3).abs() < 1e-12 && (b.dir + DVec3::Z).length() < 1e-12);
        assert_eq!(p.shade(&r).specular_rays().len(), 2);
    }

    #[test]
    fn insignificant_coefficient_drops_the_ray() {
        let p = prism("void prism1 p 5 0 0 0 -1 . 0 0");
        assert!(p.redirect(0, &ray(-DVec3::Z), DVec3::ZERO).is_none());
        assert!(p.shade(&ray(-DVec3::Z)).specular_rays().is_empty());
    }

    #[test]
    fn source_direction_variables_and_transform() {
        // The direction is DxA..: the relayed source's direction in function coordinates,
        // mapped back to world through the transform (-rz 90 both ways: identity overall).
        let p = prism("void prism1 p 7 1 DxA DyA DzA . -rz 90 0 0");
        let toward = DVec3::new(0.6, 0.0, 0.8);
        let r = p.redirect(0, &ray(-DVec3::Z), toward).expect("redirects");
        assert!((r.dir - toward).length() < 1e-9, "{:?}", r.dir);
        // A zero direction (no source: a view ray) is a compute error, no ray.
        assert!(p.redirect(0, &ray(-DVec3::Z), DVec3::ZERO).is_none());
    }

    #[test]
    fn projection_of_a_distant_direction() {
        // Sun overhead through a horizontal pane sending light along (0.5, 0, -1): the
        // image lies along -(0.5, 0, -1), as RADIANCE's dir_proj gives.
        let p = prism("void prism1 p 5 .6 .5 0 -1 . 0 0");
        let m = p
            .projection(0, DVec3::new(0.0, 0.0, 2.0), -DVec3::Z, DVec3::Z, 2.0)
            .expect("projects");
        let d = m.transform_vector3(DVec3::Z).normalize();
        assert!((d - DVec3::new(-0.5, 0.0, 1.0).normalize()).length() < 1e-12);
        // A point source at height 1 above the plane, straight above the centre: its
        // image sits on the line back from the centre along the new direction.
        let s = m.transform_point3(DVec3::new(0.0, 0.0, 3.0));
        let back = (s - DVec3::new(0.0, 0.0, 2.0)).normalize();
        assert!((back - DVec3::new(-0.5, 0.0, 1.0).normalize()).length() < 1e-12);
        // Straight through is no projection at all.
        let q = prism("void prism1 q 5 1 0 0 -1 . 0 0");
        let id = q
            .projection(0, DVec3::new(0.0, 0.0, 2.0), -DVec3::Z, DVec3::Z, 2.0)
            .expect("identity");
        assert!(id.abs_diff_eq(DAffine3::IDENTITY, 1e-12));
    }

    #[test]
    fn argument_errors_name_the_primitive() {
        let prim = Primitive {
            modifier: crate::scene::Modifier::Void,
            kind: PrimType::Prism1,
            name: "p".into(),
            args: crate::scene::Args {
                strings: vec!["1".into(), "0".into(), "0".into(), "-1".into()],
                ints: Vec::new(),
                reals: Vec::new(),
            },
            pos: None,
        };
        let e = Prism::parse(&prim, &[]).unwrap_err().to_string();
        assert!(
            e.contains("prism1") && e.contains("\"p\"") && e.contains("4 string"),
            "{e}"
        );
    }
}
