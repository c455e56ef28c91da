//! Indirect diffuse light (RADIANCE's ambient calculation without its irradiance cache):
//! the hemisphere of each ambient lobe is sampled by cosine-weighted rays stratified as
//! RADIANCE divides it (`sin^2(theta)` by `phi`). A primary ray's hit takes about `-ad` rays;
//! deeper hits take `-ad` times the shaded ray's weight, and each sample ray carries the
//! lobe's coefficient divided by the number of samples, so `-lw` ends deep bounces as in
//! RADIANCE (`-aa 0`). Beyond `-ab` bounces, or when every sample falls below the weight
//! limit, the ambient value `-av` stands in.
//!
//! With photon maps (RADIANCE's photon mapping mode, `crate::gather`): a hit reached
//! through an ambient ray (ambient depth > 0), or any hit with `-ab` < 0 (direct
//! visualisation), takes its ambient value from the global map (the precomputed one when
//! loaded) with no further sampling; a primary hit with `-ab` >= 1 samples the hemisphere
//! once, and those rays end at global photon lookups (final gather). The caustic map is
//! looked up at hits of ambient depth 0 (primary rays and their specular children), or at
//! every depth when no global map is loaded, and added. As in RADIANCE, caustic light
//! reaching a surface seen only through an ambient ray is not counted when a global map
//! is loaded (the global map holds no caustic photons when a caustic map was built
//! beside it). Photon irradiance is divided by pi: this returns radiance.
//!
//! Ambient super-sampling (`-as`) is in `supersample.rs`.
//!
//! Not yet supported: the irradiance cache (`-aa -ar`) and the `-aw` running average (the
//! `-av` value is used unweighted).

use super::trace::{RayState, Tracer};
use crate::geom::Hit;
use crate::material::{AmbientLobe, Rgb};
use crate::sampling::{stratified_cosine, SampleRng};
use rand::Rng;
use std::f64::consts::PI;

impl Tracer {
    /// Mean radiance arriving over the cosine-weighted hemisphere of `lobe` (irradiance
    /// divided by pi), which the lobe's weight multiplies.
    pub(crate) fn ambient(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        excluded: bool,
        rng: &mut SampleRng,
    ) -> Rgb {
        let a = &self.params().ambient;
        if let (Some(maps), false) = (self.photon_maps(), excluded) {
            let pos = hit.point.to_array();
            let normal = lobe.normal.to_array();
            let global = maps.has_global();
            let mut value = Rgb::BLACK;
            if maps.has_caustic() && (st.ambient_depth == 0 || !global) {
                value += Rgb::from_slice(&maps.caustic_irradiance(pos, normal)) / PI;
            }
            if global && (st.ambient_depth > 0 || a.bounces < 0) {
                return value + Rgb::from_slice(&maps.global_irradiance(pos, normal)) / PI;
            }
            return value + self.sampled_ambient(hit, lobe, st, excluded, rng);
        }
        self.sampled_ambient(hit, lobe, st, excluded, rng)
    }

    /// RADIANCE Classic's ambient value: the stratified hemisphere estimate.
    fn sampled_ambient(
        &self,
        hit: &Hit,
        lobe: &AmbientLobe,
        st: &RayState,
        excluded: bool,
        rng: &mut SampleRng,
    ) -> Rgb {
        let a = &self.params().ambient;
        let ambient_value = Rgb::from_slice(&a.value);
        if excluded || st.ambient_depth >= a.bounces || a.divisions <= 0 {
            return ambient_value;
        }
        // RADIANCE's division count: sqrt(ad * w / pi) rows of sin^2(theta) by pi times as
        // many columns, w the weight of the ray being shaded (1 for a primary ray), limited
        // so that the sample rays keep a weight above -lw.
        let coef = lobe.weight.bright().abs();
        let lw = self.params().limit_weight;
        let mut w = st.weight;
        if lw > 0.0 {
            w = w.min(0.8 * coef * st.weight / (a.divisions as f64 * lw));
        }
        let nt = (((a.divisions as f64 * w / PI).sqrt() + 0.5) as usize).max(1);
        let np = ((PI * nt as f64 + 0.5) as usize).max(1);
        // Each sample ray carries its share of the lobe's coefficient.
        let child_weight = st.weight * coef / (nt * np) as f64;
        let mut sum = Rgb::BLACK;
        let mut taken = 0usize;
        let mut strata = super::supersample::Strata {
            nt,
            np,
            values: vec![Rgb::BLACK; nt * np],
            child_weight,
        };
        for i in 0..nt {
            for j in 0..np {
                let Some(scale) = self.admit(st.level + 1, child_weight, rng) else {
                    continue;
                };
                let dir = stratified_cosine(lobe.normal, i, j, nt, np, rng.gen(), rng.gen());
                let child = RayState {
                    level: st.level + 1,
                    weight: child_weight * scale,
                    ambient_depth: st.ambient_depth + 1,
                    indirect: true,
                    primary: false,
                    irradiance: false,
                    clip: st.clip.clone(),
                    medium: st.medium.clone(),
                    aft: f64::INFINITY,
                };
                let (v, _) = self.radiance(hit.spawn_ray(dir), &child, rng);
                sum += v * scale;
                strata.values[i * np + j] = v * scale;
                taken += 1;
            }
        }
        if taken == 0 {
            // Every sample fell below the weight limit: RADIANCE falls back on -av.
            return ambient_value;
        }
        // -as: extra samples where the divisions differ most (supersample.rs), scaled by
        // the ray's weight as the divisions are.
        let extra = (a.super_samples.max(0) as f64 * w + rng.gen::<f64>()) as usize;
        if self.ambient_super_sample(hit, lobe, st, &mut strata, extra, rng) > 0 {
            sum = strata.values.iter().fold(Rgb::BLACK, |s, v| s + *v);
        }
        sum / (nt * np) as f64
    }
}
