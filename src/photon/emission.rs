//! The emission plan: every photon-emitting partition of the scene with its flux, and how a
//! photon path draws its first ray from them (RADIANCE's `pmapsrc.c`, made deterministic
//! and stratified).
//!
//! * Local sources (light, spotlight, glow with a radius) are cut into partitions of at most
//!   `-ds` times the scene cube's size ([`crate::source::partition`]). An unmodified source
//!   emits cosine-distributed (spotlights: uniformly in the cone, weighted by the cosine); a
//!   source whose material carries a pattern (`brightfunc`, `colorfunc`, ...) gets an
//!   emission distribution per partition, sampled at `-dp` cells per steradian
//!   ([`crate::source::pdf`]).
//! * Distant sources (`source` with light or glow: the sun, gensky's sky and ground) emit
//!   from the six faces of the scene cube, cut the same way, each face with one emission
//!   distribution over the source's cone (the pattern evaluated with the ray direction, as
//!   a sky function wants), or, when photon ports are given, from the ports' partitions,
//!   each with its own distribution in which directions occluded outside the port (the
//!   partition's centre does not see the source) carry nothing. Port photons start just
//!   behind the port, so the port's material scatters them first (RADIANCE's rule).
//! * A photon's flux is its source's radiance, pattern and cosine evaluated at its own
//!   point and direction, divided by the density it was drawn with (the distribution's
//!   cell), so a pattern that varies inside a cell or over a face or port is followed
//!   exactly; the distributions only steer where photons go.
//! * A local glow with a positive radius sends its photons no farther than that radius
//!   (their first flight; RADIANCE's `emitPhoton` limits the emitted ray the same way).
//!
//! Partitions are picked in proportion to their flux by a Weyl sequence over the path
//! index, so any prefix of paths covers the partitions evenly (to within a few photons),
//! whatever the thread count; within a partition the point and direction come from the
//! path's own random stream. Photons carry the plan's total flux on average.

use super::port::Port;
use crate::geom::{MaterialRef, Polygon, Ray, Warnings};
use crate::material::EmitterKind;
use crate::material::Rgb;
use crate::modifier::ModifierEval;
use crate::sampling::{mix64, SampleRng};
use crate::scene::{Modifier, ObjIndex};
use crate::source::partition::{partition, Cell};
use crate::source::pdf::{Aperture, DirectionPdf};
use crate::source::shape::cone_direction;
use crate::source::{LightSource, SourceShape};
use crate::world::World;
use glam::DVec3;
use rand::Rng;
use rayon::prelude::*;
use std::f64::consts::PI;

/// `-ds` and `-dp`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EmissionParams {
    /// Partition size relative to the scene cube (`-ds`; 0 or less: one partition).
    pub partition: f64,
    /// Emission distribution cells per steradian (`-dp`).
    pub pdf_samples: f64,
}

impl Default for EmissionParams {
    /// RADIANCE 6.1's mkpmap defaults.
    fn default() -> EmissionParams {
        EmissionParams {
            partition: 0.01,
            pdf_samples: 1000.0,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum EmissionError {
    #[error("the light sources emit no flux")]
    NoFlux,
    #[error("no flux passes the photon ports: check which side they emit to (-apo+ along the normal, -apo- against it, -apo0 both), and that they see the sky")]
    NoPortFlux,
    #[error("light source patterns: {0}")]
    Modifier(String),
}

/// One emitted photon ray.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Emitted {
    /// Index into [`EmissionPlan::sources`].
    pub source: usize,
    pub origin: DVec3,
    /// Unit direction of travel.
    pub dir: DVec3,
    /// Flux relative to one emission: its mean over paths is [`EmissionPlan::total_flux`].
    pub flux: Rgb,
    /// Longest first flight (a local glow's radius; infinite otherwise).
    pub max_dist: f64,
    /// The port the photon is emitted through: it starts just behind it, and crossing it
    /// straight (void, antimatter, glass) is part of the emission, not a bounce.
    pub port: Option<ObjIndex>,
}

/// How a partition's photons get their directions.
#[derive(Clone, Copy, Debug)]
enum Dirs {
    /// Unmodified local source: cosine about the normal at the point.
    Cosine,
    /// Unmodified spotlight: uniform in the cone, weighted by the cosine over its mean.
    Spot {
        aim: DVec3,
        cos_max: f64,
        mean_cos: f64,
    },
    /// From `pdfs[index]`; distant sources' distributions are over directions towards the
    /// source, so the photon travels the other way.
    Pdf { index: usize, toward_source: bool },
}

#[derive(Clone, Copy, Debug)]
struct Part {
    source: usize,
    /// Index into the plan's emitting shapes.
    shape: usize,
    cell: Cell,
    flux: Rgb,
    dirs: Dirs,
    /// Turns the shape's normal at a point into the one the emission cosine is taken
    /// against (ports: -1 on their emitting side, since distant distributions point
    /// towards the source).
    cos_sign: f64,
    /// Port primitive: photons start just behind it.
    port: Option<ObjIndex>,
    /// Whether the cell's points need the inside-polygon test (see
    /// [`Cell::needs_inside_test`]); set with `unit` once the plan is complete.
    tested: bool,
    /// `flux` over its channel mean, times the plan's mean flux for unpatterned local
    /// sources (spotlights: without the mean), so photons need not recompute it.
    unit: Rgb,
}

/// Every emitting partition of a scene (see the module docs).
pub struct EmissionPlan {
    sources: Vec<LightSource>,
    shapes: Vec<SourceShape>,
    pdfs: Vec<DirectionPdf>,
    parts: Vec<Part>,
    /// Cumulative channel-mean flux of `parts`.
    cdf: Vec<f64>,
    /// Per equal slice of `[0, 1)`: a partition no later than the one any `u` in the slice
    /// picks, where the search for it starts (see [`guide_table`]).
    guide: Vec<u32>,
    total: Rgb,
    weyl_start: u64,
    /// How far behind a port photons start.
    behind: f64,
    /// Per source: the modifier chain patterning its emission, if any.
    patterns: Vec<Option<MaterialRef>>,
    /// Per source: the longest first flight of its photons.
    max_dist: Vec<f64>,
    warnings: Vec<String>,
}

/// A distribution to build: one per modified local partition, per port partition and per
/// cube face.
struct PdfJob {
    source: usize,
    aperture: Aperture,
    /// Outward normal of the emitting surface (the cosine is taken against it).
    normal: DVec3,
    point: DVec3,
    /// Directions of the distribution point towards a distant source.
    distant: bool,
    seed: u64,
}

/// The scene cube: the bounding box's longest side, centred on it, with a small margin.
fn scene_cube(world: &World) -> (DVec3, f64) {
    let b = world.geometry.bounds();
    if !(b.min.is_finite() && b.max.is_finite()) || b.min.cmpgt(b.max).any() {
        return (DVec3::ZERO, 1.0);
    }
    let size = (b.max - b.min).max_element();
    let size = (size * (1.0 + 1e-4)).max(1e-6);
    ((b.min + b.max) * 0.5, size)
}

/// The six cube faces as polygons with outward normals.
fn cube_faces(centre: DVec3, size: f64) -> Vec<SourceShape> {
    let h = 0.5 * size;
    let mut faces = Vec::with_capacity(6);
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let mut n = DVec3::ZERO;
            n[axis] = sign;
            let (a, b) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut ea = DVec3::ZERO;
            ea[a] = h;
            let mut eb = DVec3::ZERO;
            eb[b] = h;
            let c = centre + n * h;
            let mut vs = [c - ea - eb, c + ea - eb, c + ea + eb, c - ea + eb];
            if (vs[1] - vs[0]).cross(vs[2] - vs[0]).dot(n) < 0.0 {
                vs.reverse();
            }
            let reals: Vec<f64> = vs.iter().flat_map(|v| v.to_array()).collect();
            if let Ok(p) = Polygon::from_args(&reals, &mut Warnings::default()) {
                faces.push(SourceShape::polygon(p));
            }
        }
    }
    faces
}

/// The modifier chain that patterns a source's emission, if any: the surface's modifier
/// when it is not the material itself or the material has its own modifiers.
fn pattern_start(world: &World, s: &LightSource) -> Option<MaterialRef> {
    let prim = world.scene.get(s.prim);
    let Modifier::Index(m) = prim.modifier else {
        return None;
    };
    let material = world.scene.get(s.material);
    let modified = m != s.material || matches!(material.modifier, Modifier::Index(_));
    modified.then_some(MaterialRef::Scene { scene: 0, index: m })
}

impl EmissionPlan {
    /// Plans the emission of `world`'s photon emitters ([`crate::source::photon_emitters`]),
    /// distant ones through `ports` when there are any.
    pub fn build(
        world: &World,
        ports: &[Port],
        params: &EmissionParams,
        seed: u64,
    ) -> Result<EmissionPlan, EmissionError> {
        let sources = crate::source::photon_emitters(world);
        let (centre, cube) = scene_cube(world);
        let size = params.partition * cube;
        let starts: Vec<Option<MaterialRef>> =
            sources.iter().map(|s| pattern_start(world, s)).collect();
        let mut shapes: Vec<SourceShape> = Vec::new();
        let mut parts: Vec<Part> = Vec::new();
        let mut jobs: Vec<PdfJob> = Vec::new();
        // Port partitions, their port primitive and whether their distribution is shared,
        // for the occlusion check.
        let mut port_parts: Vec<(usize, ObjIndex, bool)> = Vec::new();
        let faces = cube_faces(centre, cube);
        let mut face_shapes: Option<usize> = None;
        for (si, s) in sources.iter().enumerate() {
            let part_seed = mix64(seed ^ (si as u64).wrapping_mul(0x9E37_79B9));
            match &s.shape {
                SourceShape::Distant {
                    direction,
                    solid_angle,
                    ..
                } => {
                    let aperture = Aperture {
                        axis: *direction,
                        cos_max: (1.0 - solid_angle / (2.0 * PI)).clamp(-1.0, 1.0),
                    };
                    if ports.is_empty() {
                        let first = *face_shapes.get_or_insert_with(|| {
                            let first = shapes.len();
                            shapes.extend(faces.iter().cloned());
                            first
                        });
                        for (f, face) in faces.iter().enumerate() {
                            let SourceShape::Polygon {
                                polygon, centroid, ..
                            } = face
                            else {
                                continue;
                            };
                            let job = jobs.len();
                            jobs.push(PdfJob {
                                source: si,
                                aperture,
                                normal: polygon.normal,
                                point: *centroid,
                                distant: true,
                                seed: mix64(part_seed ^ f as u64),
                            });
                            for cell in partition(face, size) {
                                parts.push(Part {
                                    source: si,
                                    shape: first + f,
                                    cell,
                                    flux: Rgb::BLACK,
                                    dirs: Dirs::Pdf {
                                        index: job,
                                        toward_source: true,
                                    },
                                    cos_sign: 1.0,
                                    port: None,
                                    tested: true,
                                    unit: Rgb::BLACK,
                                });
                            }
                        }
                    } else {
                        for port in ports {
                            let shape = shapes.len();
                            shapes.push(port.shape.clone());
                            let cells = pdf_grid_cells(&aperture, params);
                            let cut = budget_size(&port.shape, size, cells);
                            // A flat port shares one distribution per source, evaluated at
                            // its centre (each partition then keeps the directions it sees
                            // the source along, below); a curved one gets one per partition
                            // about the normal at the partition's centre.
                            let shared = port.is_flat().then(|| {
                                jobs.push(PdfJob {
                                    source: si,
                                    aperture,
                                    normal: -port.normal(),
                                    point: port.shape.centre(),
                                    distant: true,
                                    seed: mix64(part_seed ^ shape as u64),
                                });
                                jobs.len() - 1
                            });
                            for (k, cell) in partition(&port.shape, cut).into_iter().enumerate() {
                                let job = shared.unwrap_or_else(|| {
                                    let (point, n) = cell.centre(&port.shape);
                                    jobs.push(PdfJob {
                                        source: si,
                                        aperture,
                                        normal: -n * port.side,
                                        point,
                                        distant: true,
                                        seed: mix64(part_seed ^ mix64(shape as u64 ^ k as u64)),
                                    });
                                    jobs.len() - 1
                                });
                                port_parts.push((parts.len(), port.prim, shared.is_some()));
                                parts.push(Part {
                                    source: si,
                                    shape,
                                    cell,
                                    flux: Rgb::BLACK,
                                    dirs: Dirs::Pdf {
                                        index: job,
                                        toward_source: true,
                                    },
                                    cos_sign: -port.side,
                                    port: Some(port.prim),
                                    tested: true,
                                    unit: Rgb::BLACK,
                                });
                            }
                        }
                    }
                }
                shape => {
                    let index = shapes.len();
                    shapes.push(shape.clone());
                    let spot = s.emitter.spot();
                    let cut = match (starts[si].is_some(), spot) {
                        (false, _) => size,
                        (true, Some(sp)) => {
                            let a = Aperture {
                                axis: sp.aim,
                                cos_max: 1.0 - sp.solid_angle / (2.0 * PI),
                            };
                            budget_size(shape, size, pdf_grid_cells(&a, params))
                        }
                        (true, None) => {
                            let a = Aperture {
                                axis: DVec3::Z,
                                cos_max: 0.0,
                            };
                            budget_size(shape, size, pdf_grid_cells(&a, params))
                        }
                    };
                    for (k, cell) in partition(shape, cut).into_iter().enumerate() {
                        if starts[si].is_some() {
                            let (point, normal) = cell.centre(shape);
                            let aperture = match spot {
                                Some(sp) => Aperture {
                                    axis: sp.aim,
                                    cos_max: 1.0 - sp.solid_angle / (2.0 * PI),
                                },
                                None => Aperture {
                                    axis: normal,
                                    cos_max: 0.0,
                                },
                            };
                            let job = jobs.len();
                            jobs.push(PdfJob {
                                source: si,
                                aperture,
                                normal,
                                point,
                                distant: false,
                                seed: mix64(part_seed ^ k as u64),
                            });
                            parts.push(Part {
                                source: si,
                                shape: index,
                                cell,
                                flux: Rgb::BLACK,
                                dirs: Dirs::Pdf {
                                    index: job,
                                    toward_source: false,
                                },
                                cos_sign: 1.0,
                                port: None,
                                tested: true,
                                unit: Rgb::BLACK,
                            });
                            continue;
                        }
                        let (flux, dirs) = match spot {
                            None => (s.emitter.radiance * (PI * cell.area), Dirs::Cosine),
                            Some(sp) => (
                                s.emitter.radiance
                                    * (cell.area * sp.solid_angle * s.spot_mean_cosine),
                                Dirs::Spot {
                                    aim: sp.aim,
                                    cos_max: 1.0 - sp.solid_angle / (2.0 * PI),
                                    mean_cos: s.spot_mean_cosine,
                                },
                            ),
                        };
                        parts.push(Part {
                            source: si,
                            shape: index,
                            cell,
                            flux,
                            dirs,
                            cos_sign: 1.0,
                            port: None,
                            tested: true,
                            unit: Rgb::BLACK,
                        });
                    }
                }
            }
        }
        let (mut pdfs, errors) = build_pdfs(world, &sources, &starts, &jobs, params);
        // Each port partition keeps the directions in which its centre sees the source.
        let masks: Vec<Option<DirectionPdf>> = port_parts
            .par_iter()
            .map(|&(p, prim, _)| {
                let part = &parts[p];
                let Dirs::Pdf { index, .. } = part.dirs else {
                    return None;
                };
                let shared = &pdfs[index];
                let (point, _) = part.cell.centre(&shapes[part.shape]);
                let visible: Vec<bool> = (0..shared.len())
                    .map(|k| sees_along(world, prim, point, shared.cell_direction(k)))
                    .collect();
                (!visible.iter().all(|&v| v)).then(|| shared.masked(|k| visible[k]))
            })
            .collect();
        for (&(p, _, shared), mask) in port_parts.iter().zip(masks) {
            if let (Some(m), Dirs::Pdf { index, .. }) = (mask, parts[p].dirs) {
                if shared {
                    parts[p].dirs = Dirs::Pdf {
                        index: pdfs.len(),
                        toward_source: true,
                    };
                    pdfs.push(m);
                } else {
                    pdfs[index] = m;
                }
            }
        }
        for part in &mut parts {
            if let Dirs::Pdf { index, .. } = part.dirs {
                part.flux = pdfs[index].integral() * part.cell.area;
            }
        }
        let mut warnings = Vec::new();
        if let Some((n, first)) = errors {
            warnings.push(format!(
                "{n} light source pattern evaluation(s) failed and were skipped; the first: {first}"
            ));
        }
        parts.retain(|p| p.flux.avg() > 0.0 && p.flux.avg().is_finite());
        if parts.is_empty() {
            let distant = sources.iter().any(LightSource::is_distant);
            return Err(if !ports.is_empty() && distant {
                EmissionError::NoPortFlux
            } else {
                EmissionError::NoFlux
            });
        }
        let mut acc = 0.0;
        let mut total = Rgb::BLACK;
        let cdf: Vec<f64> = parts
            .iter()
            .map(|p| {
                acc += p.flux.avg();
                total += p.flux;
                acc
            })
            .collect();
        let guide = guide_table(&cdf);
        let mean = total.avg();
        for part in &mut parts {
            part.tested = part.cell.needs_inside_test(&shapes[part.shape]);
            part.unit = match part.dirs {
                Dirs::Cosine => part.flux.normalized_to_avg() * mean,
                Dirs::Spot { .. } => part.flux.normalized_to_avg(),
                Dirs::Pdf { .. } => Rgb::BLACK,
            };
        }
        Ok(EmissionPlan {
            shapes,
            pdfs,
            parts,
            cdf,
            guide,
            total,
            weyl_start: mix64(seed ^ 0x6570_6d69_7373_696f),
            behind: cube * 1e-7,
            max_dist: sources.iter().map(first_flight).collect(),
            sources,
            patterns: starts,
            warnings,
        })
    }

    /// The emitters, indexed by [`Emitted::source`] (the world's sources first).
    pub fn sources(&self) -> &[LightSource] {
        &self.sources
    }

    /// Total flux of all partitions (watts per channel).
    pub fn total_flux(&self) -> Rgb {
        self.total
    }

    /// Number of emitting partitions (those with flux).
    pub fn partitions(&self) -> usize {
        self.parts.len()
    }

    /// Problems met while planning (failed pattern evaluations).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The partition path `index` emits from: stratified over the paths (module docs).
    pub fn partition_of(&self, index: u64) -> usize {
        let h = self
            .weyl_start
            .wrapping_add(index.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let u = (h >> 11) as f64 / (1u64 << 53) as f64;
        let x = u * self.cdf.last().copied().unwrap_or(0.0);
        // The first partition whose cumulative flux exceeds x (a binary search's answer),
        // found by a short scan from the guide's conservative start.
        let slice = ((u * self.guide.len() as f64) as usize).min(self.guide.len() - 1);
        let mut i = self.guide[slice] as usize;
        while i < self.cdf.len() && self.cdf[i] <= x {
            i += 1;
        }
        i.min(self.parts.len() - 1)
    }

    /// The first ray of path `index`, its remaining random numbers from `rng`. `world` is
    /// the one the plan was built for; `ev` is made on the first patterned emission.
    pub fn emit<'w>(
        &self,
        world: &'w World,
        index: u64,
        rng: &mut SampleRng,
        ev: &mut Option<ModifierEval<'w>>,
    ) -> Emitted {
        let part = &self.parts[self.partition_of(index)];
        let shape = &self.shapes[part.shape];
        let (a, b) = (rng.gen(), rng.gen());
        let (point, normal) = if part.tested {
            part.cell.point(shape, a, b)
        } else {
            part.cell.point_untested(shape, a, b)
        };
        let mean = self.total.avg();
        let (dir, flux) = match part.dirs {
            Dirs::Cosine => (
                crate::sampling::cosine_hemisphere(normal, rng.gen(), rng.gen()),
                part.unit,
            ),
            Dirs::Spot {
                aim,
                cos_max,
                mean_cos,
            } => {
                let dir = cone_direction(aim, cos_max, rng.gen(), rng.gen());
                let w = if mean_cos > 0.0 {
                    dir.dot(normal).max(0.0) / mean_cos
                } else {
                    0.0
                };
                (dir, part.unit * (mean * w))
            }
            Dirs::Pdf {
                index,
                toward_source,
            } => match self.pdfs[index].sample([rng.gen(), rng.gen(), rng.gen()]) {
                Some((d, cell)) => {
                    // The emission at this photon's own point and direction over the
                    // density it was drawn with (the cell's value over the partition's
                    // integral): unbiased whatever the pattern does inside the cell.
                    let n = normal * part.cos_sign;
                    let cos = d.dot(n);
                    let travel = if toward_source { -d } else { d };
                    let source = &self.sources[part.source];
                    let value = if cos > 0.0 && cell.avg() > 0.0 {
                        let pattern = match self.patterns[part.source] {
                            Some(start) => {
                                let ev = ev.get_or_insert_with(|| world.evaluator());
                                pattern_at(world, start, point, n, -travel, cos, ev)
                            }
                            None => Rgb::WHITE,
                        };
                        source.emitter.radiance * pattern * (cos * mean / cell.avg())
                    } else {
                        Rgb::BLACK
                    };
                    (travel, value)
                }
                None => (normal, Rgb::BLACK),
            },
        };
        let origin = match part.port {
            Some(_) => point - dir * self.behind,
            None => point,
        };
        Emitted {
            source: part.source,
            origin,
            dir,
            flux,
            max_dist: self.max_dist[part.source],
            port: part.port,
        }
    }
}

/// The guide of [`EmissionPlan::partition_of`]: one slice of `[0, 1)` per partition, each
/// starting at the first partition whose cumulative flux exceeds the slice's lower end,
/// lowered by far more than rounding, so that no `x` drawn in the slice can belong to an
/// earlier partition.
fn guide_table(cdf: &[f64]) -> Vec<u32> {
    let total = cdf.last().copied().unwrap_or(0.0);
    let slices = cdf.len().max(1);
    (0..slices)
        .map(|b| {
            let low = (b as f64 / slices as f64) * total * (1.0 - 1e-9);
            cdf.partition_point(|&c| c <= low) as u32
        })
        .collect()
}

/// RADIANCE's FTINY: a glow radius below it is no radius.
const FTINY: f64 = 1e-6;

/// How far a source's photons fly before their first hit at most: a local glow's radius
/// (RADIANCE's `emitPhoton` limits the emitted ray so), unlimited otherwise.
fn first_flight(s: &LightSource) -> f64 {
    match s.emitter.kind {
        EmitterKind::Glow { max_radius } if !s.is_distant() && max_radius > FTINY => max_radius,
        _ => f64::INFINITY,
    }
}

/// The pattern colour of the chain from `start` for a ray arriving at the emitting
/// surface's `point` along `toward` (towards the source), the surface normal `normal` and
/// `rdot` the cosine between them, as RADIANCE's `initPhotonEmission` sets up its ray.
fn pattern_at(
    world: &World,
    start: MaterialRef,
    point: DVec3,
    normal: DVec3,
    toward: DVec3,
    rdot: f64,
    ev: &mut ModifierEval<'_>,
) -> Rgb {
    let vars = crate::func::ray::RayVars {
        dir: toward,
        normal,
        point,
        rdot,
        ..Default::default()
    };
    let mut p = Rgb::BLACK;
    for b in world.modifiers.resolve(start, &vars, None, ev) {
        if b.material.is_some() {
            p += b.pattern * b.weight;
        }
    }
    p
}

/// Most distribution cells one emitter's partitions may hold in all (24 bytes each): a
/// patterned source or a port is partitioned more coarsely than `-ds` asks when its
/// partitions times the `-dp` grid would exceed this.
const PDF_CELL_BUDGET: usize = 1 << 23;

fn pdf_grid_cells(aperture: &Aperture, params: &EmissionParams) -> usize {
    let (nt, np) = crate::source::pdf::grid(aperture, params.pdf_samples);
    nt as usize * np as usize
}

/// The partition size for `shape` so that its partitions times `cells` stay within
/// [`PDF_CELL_BUDGET`].
fn budget_size(shape: &SourceShape, size: f64, cells: usize) -> f64 {
    let most = (PDF_CELL_BUDGET / cells.max(1)).max(1);
    let n = partition(shape, size).len();
    if n <= most {
        size
    } else {
        // Partitions go as 1/size^2: grow the size until they fit.
        let mut s = size * (n as f64 / most as f64).sqrt();
        while partition(shape, s).len() > most {
            s *= 1.1;
        }
        s
    }
}

/// Whether a ray from `point` along `dir` escapes the scene (the port `prim` itself aside):
/// the port partition sees a distant source in that direction.
fn sees_along(world: &World, prim: ObjIndex, point: DVec3, dir: DVec3) -> bool {
    let eps = (point.abs().max_element() + 1.0) * 1e-9;
    let ray = Ray::new(point + dir * eps, dir);
    world
        .geometry
        .intersect_filtered(&ray, f64::INFINITY, &|h| {
            !(h.scene == 0 && h.mesh.is_none() && h.chain.as_slice() == [prim])
        })
        .is_none()
}

/// First failure count and message of the pattern evaluations, if any failed.
type EvalErrors = Option<(u64, String)>;

/// Builds the distributions in parallel, one evaluator per worker.
fn build_pdfs(
    world: &World,
    sources: &[LightSource],
    starts: &[Option<MaterialRef>],
    jobs: &[PdfJob],
    params: &EmissionParams,
) -> (Vec<DirectionPdf>, EvalErrors) {
    let results: Vec<(DirectionPdf, u64, Option<String>)> = jobs
        .par_iter()
        .map_init(
            || world.evaluator(),
            |ev, job| {
                let before = ev.errors().0;
                let pdf = build_one(
                    world,
                    &sources[job.source],
                    starts[job.source],
                    ev,
                    job,
                    params,
                );
                let (after, first) = (ev.errors().0, ev.errors().1.map(str::to_string));
                (pdf, after - before, first)
            },
        )
        .collect();
    let mut errors: EvalErrors = None;
    let mut pdfs = Vec::with_capacity(results.len());
    for (pdf, n, first) in results {
        if n > 0 {
            let e = errors.get_or_insert((0, first.unwrap_or_default()));
            e.0 += n;
        }
        pdfs.push(pdf);
    }
    (pdfs, errors)
}

fn build_one(
    world: &World,
    source: &LightSource,
    start: Option<MaterialRef>,
    ev: &mut ModifierEval<'_>,
    job: &PdfJob,
    params: &EmissionParams,
) -> DirectionPdf {
    let mut rng = crate::sampling::stream(job.seed, super::trace::PHOTON_DOMAIN ^ 0x0070_6466, 0);
    let radiance = source.emitter.radiance;
    DirectionPdf::build(
        job.aperture,
        params.pdf_samples,
        || (rng.gen(), rng.gen()),
        |d| {
            // Distant distributions hold directions towards the source, local ones the
            // direction of travel; the cosine is against the emitting normal either way.
            let cos = d.dot(job.normal);
            if cos <= 0.0 {
                return Rgb::BLACK;
            }
            let pattern = match start {
                // A ray arriving at the source: towards it, as the renderer sees it.
                Some(start) => {
                    let toward = if job.distant { d } else { -d };
                    pattern_at(world, start, job.point, job.normal, toward, cos, ev)
                }
                None => Rgb::WHITE,
            };
            radiance * pattern * cos
        },
    )
}

#[cfg(test)]
mod tests;
