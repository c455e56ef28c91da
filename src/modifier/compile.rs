//! Compiling a scene's patterns, textures and mixtures: arguments read as RADIANCE reads
//! them (p_func.c, p_data.c, t_func.c, t_data.c, mx_func.c, mx_data.c), function files
//! loaded once into one program, data files and pictures loaded once and shared.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::func::data::DataFile;
use crate::func::ray::{renderer_builder, FuncTransform};
use crate::func::{ContextId, FuncProgram, Handle, ProgramBuilder};
use crate::picture::Picture;
use crate::scene::{Modifier, ObjIndex, PrimType, Primitive, TypeClass};

use super::error::ModifierError;
use super::picture::PictData;
use super::text::{Font, TextBlock};
use super::{Entry, Kind, Node, NodeKind, OutputFunc, Source};

/// Where auxiliary files are found.
#[derive(Clone, Debug, Default)]
pub struct CompileOptions {
    /// Directories searched first for function files, data files and pictures (e.g. the
    /// scene's RAYPATH); then RAYPATH from the environment and radphoton's `lib/`.
    pub search_path: Vec<PathBuf>,
}

/// The arguments of one modifier, read but not yet compiled against the program.
enum Spec {
    Func {
        exprs: Vec<String>,
    },
    Data {
        files: Vec<Arc<DataFile>>,
        coords: Vec<String>,
        funcs: Vec<String>,
    },
    Pict {
        pict: Arc<PictData>,
        coords: [String; 2],
        funcs: Vec<String>,
    },
    Text {
        block: Arc<TextBlock>,
        fore: [f64; 3],
        back: [f64; 3],
    },
}

struct Pending {
    slot: usize,
    index: ObjIndex,
    at: String,
    what: String,
    kind: Kind,
    ctx: ContextId,
    spec: Spec,
    xf: FuncTransform,
    args: Vec<f64>,
}

/// Shared loading state: the program being built and the files loaded so far.
struct Loader<'o> {
    opts: &'o CompileOptions,
    builder: ProgramBuilder,
    cal: HashMap<PathBuf, ContextId>,
    data: HashMap<String, Arc<DataFile>>,
    picts: HashMap<String, Arc<PictData>>,
    fonts: HashMap<String, Arc<Font>>,
}

pub(super) struct Compiled {
    pub prog: FuncProgram,
    pub entries: Vec<Entry>,
    pub tables: Vec<HashMap<ObjIndex, Node>>,
    pub warnings: Vec<String>,
}

fn label(prim: &Primitive) -> (String, String) {
    let at = prim
        .pos
        .as_ref()
        .map_or_else(|| "(frozen octree)".to_string(), |p| p.to_string());
    (at, format!("{} \"{}\"", prim.kind, prim.name))
}

fn find(opts: &CompileOptions, name: &str) -> Option<PathBuf> {
    let p = Path::new(name);
    if !p.is_absolute() {
        for d in &opts.search_path {
            let c = d.join(name);
            if c.is_file() {
                return Some(c);
            }
        }
    }
    crate::func::path::find_file(name)
}

impl Loader<'_> {
    fn function_file(&mut self, name: &str) -> Result<ContextId, crate::func::LoadError> {
        if name == "." {
            return Ok(ContextId::GLOBAL);
        }
        let path = find(self.opts, name)
            .ok_or_else(|| crate::func::LoadError::NotFound(name.to_string()))?;
        let key = path.canonicalize().unwrap_or_else(|_| path.clone());
        if let Some(&c) = self.cal.get(&key) {
            return Ok(c);
        }
        let text = std::fs::read_to_string(&path).map_err(|source| crate::func::LoadError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let ctx = self.builder.context(&crate::func::path::context_name(name));
        self.builder
            .add_source(&path.display().to_string(), &text, ctx)?;
        self.cal.insert(key, ctx);
        Ok(ctx)
    }

    fn data_file(&mut self, name: &str) -> Result<Arc<DataFile>, crate::func::data::DataError> {
        if let Some(d) = self.data.get(name) {
            return Ok(d.clone());
        }
        let d = match find(self.opts, name) {
            Some(p) => DataFile::load(p)?,
            None => DataFile::load(name)?,
        };
        let d = Arc::new(d);
        self.data.insert(name.to_string(), d.clone());
        Ok(d)
    }

    fn picture(&mut self, name: &str) -> Result<Arc<PictData>, String> {
        if let Some(p) = self.picts.get(name) {
            return Ok(p.clone());
        }
        let path = find(self.opts, name).ok_or_else(|| {
            "not found (searched the scene's path, RAYPATH and the shipped library)".to_string()
        })?;
        let pic = Picture::read(&path).map_err(|e| e.to_string())?;
        if pic.width < 2 || pic.height < 2 {
            return Err(format!(
                "{}x{} pixels: at least 2x2 needed to interpolate",
                pic.width, pic.height
            ));
        }
        let p = Arc::new(PictData::from_picture(&pic));
        self.picts.insert(name.to_string(), p.clone());
        Ok(p)
    }

    /// A font file, loaded once; messages for a missing file start "cannot find".
    fn font(&mut self, name: &str) -> Result<Arc<Font>, String> {
        if let Some(f) = self.fonts.get(name) {
            return Ok(f.clone());
        }
        let path = find(self.opts, name).ok_or_else(|| {
            format!("cannot find font file \"{name}\" (RADIANCE's fonts are in its lib/: put it on RAYPATH)")
        })?;
        let text = std::fs::read(&path)
            .map_err(|e| format!("cannot read font file \"{}\": {e}", path.display()))?;
        let font = Font::parse(&String::from_utf8_lossy(&text), &path.display().to_string())?;
        let font = Arc::new(font);
        self.fonts.insert(name.to_string(), font.clone());
        Ok(font)
    }

    /// The lines of a text pattern's text file (RAYPATH search), as bytes.
    fn text_lines(&self, name: &str) -> Result<Vec<Vec<u8>>, String> {
        let path =
            find(self.opts, name).ok_or_else(|| format!("cannot find text file \"{name}\""))?;
        let bytes = std::fs::read(&path)
            .map_err(|e| format!("cannot read text file \"{}\": {e}", path.display()))?;
        let mut lines: Vec<Vec<u8>> = bytes.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect();
        // A final newline ends the last line rather than starting an empty one.
        if bytes.last() == Some(&b'\n') {
            lines.pop();
        }
        Ok(lines)
    }

    /// Reads one pattern, texture or mixture primitive's arguments and loads its files.
    fn read(
        &mut self,
        prims: &[Primitive],
        slot: usize,
        index: ObjIndex,
    ) -> Result<Pending, ModifierError> {
        let prim = &prims[index as usize];
        let (at, what) = label(prim);
        let s = &prim.args.strings;
        let bad = |message: String| ModifierError::Arguments {
            at: at.clone(),
            what: what.clone(),
            message,
        };
        let need = |n: usize, form: &str| {
            if s.len() < n {
                Err(bad(format!(
                    "bad # arguments: {} string arguments given, expected {form}",
                    s.len()
                )))
            } else {
                Ok(())
            }
        };
        let unsupported = |message: &str| ModifierError::Unsupported {
            at: at.clone(),
            what: what.clone(),
            message: message.to_string(),
        };
        let fn_err = |source| ModifierError::Function {
            at: at.clone(),
            what: what.clone(),
            cause: Box::new(source),
        };
        let data_err = |source| ModifierError::Data {
            at: at.clone(),
            what: what.clone(),
            cause: Box::new(source),
        };
        let xf_from = |start: usize, scan: bool| {
            let r = if scan {
                FuncTransform::from_modifier_args(s, start)
            } else {
                FuncTransform::from_xform_args(&s[start.min(s.len())..])
            };
            r.or_else(|e| {
                // RADIANCE's transforms also take `-i` (iteration), which xform writes
                // into the modifiers of frozen octrees.
                let from = if scan {
                    s.iter()
                        .skip(start)
                        .position(|a| a.starts_with('-'))
                        .map_or(s.len(), |i| start + i)
                } else {
                    start.min(s.len())
                };
                crate::transform::Transform::from_args(&s[from..])
                    .map(|t| FuncTransform {
                        to_local: glam::DAffine3::from_mat4(t.inverse),
                        scale: 1.0 / t.scale,
                    })
                    .map_err(|_| e)
            })
            .map_err(|e| bad(e.to_string()))
        };
        let mixer = |name: &str| -> Result<Option<ObjIndex>, ModifierError> {
            if name == "void" {
                return Ok(None);
            }
            // RADIANCE's lastmod: the latest modifier of that name defined before the mixture.
            prims[..index as usize]
                .iter()
                .rposition(|p| p.name == name && p.kind.is_modifier())
                .map(|i| Some(i as ObjIndex))
                .ok_or_else(|| ModifierError::UndefinedModifier {
                    at: at.clone(),
                    what: what.clone(),
                    name: name.to_string(),
                })
        };
        use PrimType as T;
        let (kind, file_at, spec, xf) = match prim.kind {
            T::ColorFunc | T::TexFunc => {
                need(4, "red green blue funcfile [transform]")?;
                let kind = if prim.kind == T::ColorFunc {
                    Kind::Color
                } else {
                    Kind::Texture
                };
                let spec = Spec::Func {
                    exprs: s[..3].to_vec(),
                };
                (kind, 3, spec, xf_from(4, true)?)
            }
            T::BrightFunc => {
                need(2, "refl funcfile [transform]")?;
                let spec = Spec::Func {
                    exprs: vec![s[0].clone()],
                };
                (Kind::Bright, 1, spec, xf_from(2, true)?)
            }
            T::MixFunc => {
                need(4, "foreground background vname funcfile [transform]")?;
                let kind = Kind::Mix {
                    fore: mixer(&s[0])?,
                    back: mixer(&s[1])?,
                };
                let spec = Spec::Func {
                    exprs: vec![s[2].clone()],
                };
                (kind, 3, spec, xf_from(4, true)?)
            }
            T::BrightData | T::ColorData | T::TexData | T::MixData => {
                // (functions, data files, the function file's position)
                let (nfunc, nfile, kind) = match prim.kind {
                    T::BrightData => (1, 1, Kind::Bright),
                    T::ColorData => (3, 3, Kind::Color),
                    T::TexData => (3, 3, Kind::Texture),
                    _ => {
                        need(5, "foreground background func datafile funcfile x1 ..")?;
                        (
                            1,
                            1,
                            Kind::Mix {
                                fore: mixer(&s[0])?,
                                back: mixer(&s[1])?,
                            },
                        )
                    }
                };
                let skip = if matches!(kind, Kind::Mix { .. }) {
                    2
                } else {
                    0
                };
                let file_at = skip + nfunc + nfile;
                need(
                    file_at + 2,
                    "functions, data files, funcfile and coordinates",
                )?;
                let mut files = Vec::new();
                for name in &s[skip + nfunc..file_at] {
                    files.push(self.data_file(name).map_err(data_err)?);
                }
                let nd = files[0].dimensions();
                if files.iter().any(|f| f.dimensions() != nd) {
                    return Err(bad(
                        "dimension error: data files differ in dimensions".into()
                    ));
                }
                need(
                    file_at + 1 + nd,
                    &format!("{nd} coordinates after the funcfile"),
                )?;
                let spec = Spec::Data {
                    files,
                    coords: s[file_at + 1..file_at + 1 + nd].to_vec(),
                    funcs: s[skip..skip + nfunc].to_vec(),
                };
                (kind, file_at, spec, xf_from(file_at + 1 + nd, false)?)
            }
            T::ColorPict | T::MixPict => {
                let (kind, skip, nfunc) = if prim.kind == T::ColorPict {
                    need(7, "rfunc gfunc bfunc pictfile funcfile u v [transform]")?;
                    (Kind::Color, 0, 3)
                } else {
                    need(
                        7,
                        "foreground background func pictfile funcfile u v [transform]",
                    )?;
                    let kind = Kind::Mix {
                        fore: mixer(&s[0])?,
                        back: mixer(&s[1])?,
                    };
                    (kind, 2, 1)
                };
                let pfile = skip + nfunc;
                let pict = self
                    .picture(&s[pfile])
                    .map_err(|message| ModifierError::Picture {
                        at: at.clone(),
                        what: what.clone(),
                        file: s[pfile].clone(),
                        message,
                    })?;
                let spec = Spec::Pict {
                    pict,
                    coords: [s[pfile + 2].clone(), s[pfile + 3].clone()],
                    funcs: s[skip..skip + nfunc].to_vec(),
                };
                (kind, pfile + 1, spec, xf_from(pfile + 4, false)?)
            }
            T::ColorText | T::BrightText | T::MixText => {
                // Positions of the font and the text (file or first word), and of the
                // optional spacing among the reals.
                let (font_at, text_at, spacing_at) = match prim.kind {
                    T::MixText => (2, 3, 9),
                    T::BrightText => (0, 1, 11),
                    _ => (0, 1, 15),
                };
                let r = &prim.args.reals;
                if s.len() < text_at + 1 || r.len() < spacing_at {
                    return Err(bad(format!(
                        "bad # arguments: {} string and {} real arguments given, expected at \
                         least {} and {spacing_at}",
                        s.len(),
                        r.len(),
                        text_at + 1
                    )));
                }
                let text_err = |message: String| ModifierError::Text {
                    at: at.clone(),
                    what: what.clone(),
                    message,
                };
                let kind = if prim.kind == T::MixText {
                    Kind::Mix {
                        fore: mixer(&s[0])?,
                        back: mixer(&s[1])?,
                    }
                } else if prim.kind == T::BrightText {
                    Kind::Bright
                } else {
                    Kind::Color
                };
                let font = self.font(&s[font_at]).map_err(text_err)?;
                let lines = if s.len() - text_at > 1 {
                    // The words after the text file's place make one line.
                    vec![s[text_at + 1..].join(" ").into_bytes()]
                } else {
                    self.text_lines(&s[text_at]).map_err(text_err)?
                };
                let v3 = |i: usize| glam::DVec3::new(r[i], r[i + 1], r[i + 2]);
                let block =
                    TextBlock::new(font, lines, v3(0), v3(3), v3(6), r.get(spacing_at).copied())
                        .map_err(bad)?;
                let (fore, back) = match prim.kind {
                    T::BrightText => ([r[9]; 3], [r[10]; 3]),
                    T::ColorText => ([r[9], r[10], r[11]], [r[12], r[13], r[14]]),
                    _ => ([1.0; 3], [0.0; 3]),
                };
                return Ok(Pending {
                    slot,
                    index,
                    at,
                    what,
                    kind,
                    ctx: ContextId::GLOBAL,
                    spec: Spec::Text {
                        block: Arc::new(block),
                        fore,
                        back,
                    },
                    xf: FuncTransform::IDENTITY,
                    args: r.clone(),
                });
            }
            T::Spectrum | T::SpecFile | T::SpecFunc | T::SpecData | T::SpecPict => {
                return Err(unsupported(
                    "spectral patterns are not yet supported (no reduction to RGB)",
                ))
            }
            other => return Err(bad(format!("{other} is not a pattern, texture or mixture"))),
        };
        let ctx = self.function_file(&s[file_at]).map_err(fn_err)?;
        Ok(Pending {
            slot,
            index,
            at,
            what,
            kind,
            ctx,
            spec,
            xf,
            args: prim.args.reals.clone(),
        })
    }
}

/// Compiles one pending modifier's expressions against the built program.
fn finish(prog: &FuncProgram, p: Pending) -> Result<Entry, ModifierError> {
    let handle = |text: &str| -> Result<Handle, ModifierError> {
        prog.name_or_expression(text, p.ctx, &format!("{} argument", p.what))
            .map_err(|source| ModifierError::Function {
                at: p.at.clone(),
                what: p.what.clone(),
                cause: Box::new(source),
            })
    };
    // Output functions of data and pictures take the channel's value, or all three values
    // when they are defined with three arguments (RADIANCE's fundefined test).
    let outputs = |names: &[String], all: Option<bool>| -> Result<Vec<OutputFunc>, ModifierError> {
        names
            .iter()
            .map(|n| {
                let h = handle(n)?;
                let all = all.unwrap_or_else(|| h.arity().is_some_and(|a| a >= 3));
                Ok(OutputFunc { handle: h, all })
            })
            .collect()
    };
    let source = match &p.spec {
        Spec::Func { exprs } => Source::Func {
            exprs: exprs.iter().map(|e| handle(e)).collect::<Result<_, _>>()?,
        },
        Spec::Data {
            files,
            coords,
            funcs,
        } => {
            let all = match p.kind {
                Kind::Texture => Some(true),
                Kind::Color => None,
                _ => Some(false),
            };
            Source::Data {
                files: files.clone(),
                coords: coords.iter().map(|e| handle(e)).collect::<Result<_, _>>()?,
                funcs: outputs(funcs, all)?,
            }
        }
        Spec::Pict {
            pict,
            coords,
            funcs,
        } => {
            let all = match p.kind {
                Kind::Color => None,
                _ => Some(true),
            };
            Source::Pict {
                pict: pict.clone(),
                coords: [handle(&coords[0])?, handle(&coords[1])?],
                funcs: outputs(funcs, all)?,
            }
        }
        Spec::Text { block, fore, back } => Source::Text {
            block: block.clone(),
            fore: *fore,
            back: *back,
        },
    };
    Ok(Entry {
        kind: p.kind,
        source,
        xf: p.xf,
        args: p.args,
        label: format!("{}: {}", p.at, p.what),
    })
}

/// A `mixtext` whose font or text file is missing shows its background everywhere
/// (where there is no text), rather than nothing.
fn text_background(
    prims: &[Primitive],
    prim: &Primitive,
    i: ObjIndex,
    e: &ModifierError,
) -> NodeKind {
    if prim.kind != PrimType::MixText
        || !(matches!(e, ModifierError::Unsupported { .. }) || missing_file(e))
    {
        return NodeKind::Ignored;
    }
    match prim.args.strings.get(1).map(String::as_str) {
        Some("void") | None => NodeKind::Background(None),
        Some(name) => prims[..i as usize]
            .iter()
            .rposition(|p| p.name == name && p.kind.is_modifier())
            .map_or(NodeKind::Ignored, |b| {
                NodeKind::Background(Some(b as ObjIndex))
            }),
    }
}

/// Every modifier reachable from a surface of the scenes, or in a mesh's own list.
fn used_modifiers(
    scenes: &[&[Primitive]],
    meshes: &[&[Primitive]],
    mixes: &HashMap<(usize, ObjIndex), [Option<ObjIndex>; 2]>,
) -> std::collections::HashSet<(usize, ObjIndex)> {
    let mut used = std::collections::HashSet::new();
    let mut work: Vec<(usize, ObjIndex)> = Vec::new();
    for (slot, prims) in scenes.iter().enumerate() {
        for p in prims.iter().filter(|p| p.kind.is_surface()) {
            if let Modifier::Index(m) = p.modifier {
                work.push((slot, m));
            }
        }
    }
    for (k, prims) in meshes.iter().enumerate() {
        work.extend((0..prims.len() as ObjIndex).map(|i| (scenes.len() + k, i)));
    }
    let tables: Vec<&[Primitive]> = scenes.iter().chain(meshes.iter()).copied().collect();
    while let Some((slot, i)) = work.pop() {
        if !used.insert((slot, i)) {
            continue;
        }
        let Some(p) = tables[slot].get(i as usize) else {
            continue;
        };
        if let Modifier::Index(m) = p.modifier {
            work.push((slot, m));
        }
        if let Some(fb) = mixes.get(&(slot, i)) {
            work.extend(fb.iter().flatten().map(|&m| (slot, m)));
        }
    }
    used
}

/// Whether a compile failure is a file that cannot be found (rather than bad input).
fn missing_file(e: &ModifierError) -> bool {
    match e {
        ModifierError::Function { cause, .. } => {
            matches!(**cause, crate::func::LoadError::NotFound(_))
        }
        ModifierError::Picture { message, .. } => message.starts_with("not found"),
        ModifierError::Text { message, .. } => message.starts_with("cannot find"),
        ModifierError::Data { cause, .. } => {
            let m = cause.to_string();
            m.contains("not found") || m.contains("No such file") || m.contains("cannot find")
        }
        _ => false,
    }
}

pub(super) fn compile(
    scenes: &[&[Primitive]],
    meshes: &[&[Primitive]],
    opts: &CompileOptions,
) -> Result<Compiled, ModifierError> {
    let mut loader = Loader {
        opts,
        builder: renderer_builder(),
        cal: HashMap::new(),
        data: HashMap::new(),
        picts: HashMap::new(),
        fonts: HashMap::new(),
    };
    let all: Vec<&[Primitive]> = scenes.iter().chain(meshes.iter()).copied().collect();
    let mut tables: Vec<HashMap<ObjIndex, Node>> = vec![HashMap::new(); all.len()];
    let mut pending = Vec::new();
    let mut failed: Vec<(usize, ObjIndex, ModifierError)> = Vec::new();
    let mut mixes = HashMap::new();
    for (slot, prims) in all.iter().enumerate() {
        for (i, prim) in prims.iter().enumerate() {
            let i = i as ObjIndex;
            let next = match prim.modifier {
                Modifier::Index(m) => Some(m),
                Modifier::Void => None,
            };
            let kind = match prim.kind.class() {
                TypeClass::Surface => continue,
                TypeClass::Material => NodeKind::Material,
                _ => match loader.read(prims, slot, i) {
                    Ok(p) => {
                        if let Kind::Mix { fore, back } = p.kind {
                            mixes.insert((slot, i), [fore, back]);
                        }
                        pending.push(p);
                        NodeKind::Ignored
                    }
                    Err(e) => {
                        let fallback = text_background(prims, prim, i, &e);
                        failed.push((slot, i, e));
                        fallback
                    }
                },
            };
            tables[slot].insert(i, Node { kind, next });
        }
    }
    let prog = loader
        .builder
        .build()
        .map_err(|e| ModifierError::Program(Box::new(e)))?;
    let mut entries = Vec::new();
    for p in pending {
        let (slot, index) = (p.slot, p.index);
        match finish(&prog, p) {
            Ok(e) => {
                let kind = match e.kind {
                    Kind::Mix { .. } => NodeKind::Mix(entries.len() as u32),
                    _ => NodeKind::Apply(entries.len() as u32),
                };
                entries.push(e);
                if let Some(n) = tables[slot].get_mut(&index) {
                    n.kind = kind;
                }
            }
            Err(e) => failed.push((slot, index, e)),
        }
    }
    let used = used_modifiers(scenes, meshes, &mixes);
    let mut warnings = Vec::new();
    failed.sort_by_key(|(s, i, _)| (*s, *i));
    for (slot, i, e) in failed {
        let in_use = used.contains(&(slot, i));
        match e {
            ModifierError::Unsupported { .. } => {
                warnings.push(format!("{e}; ignored (the material is used without it)"))
            }
            // A missing file (RADIANCE's own rev.cal or a photographed sky not copied
            // along, say): the scene still renders, without that modifier, and says so.
            e if missing_file(&e) => {
                warnings.push(format!("{e}; ignored (the material is used without it)"))
            }
            e if in_use => return Err(e),
            e => warnings.push(format!("{e} (unused, ignored)")),
        }
    }
    Ok(Compiled {
        prog,
        entries,
        tables,
        warnings,
    })
}
