//! Text patterns (`colortext`, `brighttext`, `mixtext`): RADIANCE's polygonal font files,
//! its three line-spacing schemes, and the test of whether a point lies inside a glyph.
//!
//! A font file (RADIANCE's `*.fnt`, e.g. `helvet.fnt` in RADIANCE's `lib/`, found on
//! RAYPATH) is a list of integers: for each glyph its character code (1-255), its vertex
//! count, then the vertices' x y pairs on a 0-255 grid (y up). A glyph with no vertices is
//! a space. A glyph's polygon may wind through holes (an even-odd test decides inside).
//!
//! The text block starts at the upper left anchor; the right vector `R` spans one
//! character cell (255 font units, or the font's mean width plus the spacing in
//! proportional modes) and the down vector `D` one line. Points are located by the dual
//! basis of (R, D) in their plane, so slanted cells work, as RADIANCE's `intext` does.

use std::sync::Arc;

use glam::DVec3;

/// RADIANCE's FTINY; motion vectors shorter than FTINY^2 are rejected.
const FTINY: f64 = 1e-6;

/// Glyph coordinates span 0..=255; a uniform cell is this wide.
const CELL: i32 = 255;

/// One glyph: its outline (font units) and bounding box.
#[derive(Debug, Clone)]
struct Glyph {
    verts: Vec<[i32; 2]>,
    left: i32,
    right: i32,
    bottom: i32,
    top: i32,
}

/// A loaded font: up to 255 glyphs and the mean glyph size.
#[derive(Debug)]
pub struct Font {
    glyphs: Vec<Option<Glyph>>,
    /// Mean width of glyphs with an extent (RADIANCE's `mwidth`, integer division).
    mean_width: i32,
}

impl Font {
    /// Parses a font file's text; `name` is used in messages only.
    pub fn parse(text: &str, name: &str) -> Result<Font, String> {
        let mut words = text.split_whitespace();
        let mut glyphs: Vec<Option<Glyph>> = vec![None; 256];
        let (mut wsum, mut count) = (0i64, 0i64);
        let int = |w: &str| -> Result<i64, String> {
            w.parse::<i64>()
                .map_err(|_| format!("non-integer \"{w}\" in font file \"{name}\""))
        };
        while let Some(w) = words.next() {
            let code = int(w)?;
            if !(1..=255).contains(&code) {
                return Err(format!(
                    "illegal character ({code}) in font file \"{name}\""
                ));
            }
            let code = code as usize;
            if glyphs[code].is_some() {
                return Err(format!(
                    "duplicate character ({code}) in font file \"{name}\""
                ));
            }
            let nverts = match words.next().map(int) {
                Some(Ok(n)) if (0..=32000).contains(&n) => n as usize,
                _ => {
                    return Err(format!(
                        "bad # vertices for character ({code}) in font file \"{name}\""
                    ))
                }
            };
            let mut g = Glyph {
                verts: Vec::with_capacity(nverts),
                left: 128,
                right: 128,
                bottom: 128,
                top: 128,
            };
            for _ in 0..nverts {
                let mut xy = [0i32; 2];
                for c in &mut xy {
                    *c = match words.next().map(int) {
                        Some(Ok(v)) if (0..=255).contains(&v) => v as i32,
                        _ => {
                            return Err(format!(
                                "bad vertex for character ({code}) in font file \"{name}\""
                            ))
                        }
                    };
                }
                g.left = g.left.min(xy[0]);
                g.right = g.right.max(xy[0]);
                g.bottom = g.bottom.min(xy[1]);
                g.top = g.top.max(xy[1]);
                g.verts.push(xy);
            }
            if g.right > g.left && g.top > g.bottom {
                count += 1;
                wsum += i64::from(g.right - g.left);
            }
            glyphs[code] = Some(g);
        }
        let mean_width = if count > 0 { (wsum / count) as i32 } else { 0 };
        Ok(Font { glyphs, mean_width })
    }

    fn glyph(&self, c: u8) -> Option<&Glyph> {
        self.glyphs[c as usize].as_ref()
    }
}

impl Glyph {
    /// Whether (x, y) (font units, in [0, 255)) is inside the outline: even-odd crossings
    /// of a ray along +x, tested at the centre of the point's unit square so no vertex
    /// lies exactly on it (as RADIANCE's `inglyph`).
    fn contains(&self, x: f64, y: f64) -> bool {
        let (xi, yi) = (x as i32, y as i32);
        if self.left > xi || self.right <= xi || self.bottom > yi || self.top <= yi {
            return false;
        }
        let (xh, yh) = (xi << 1 | 1, yi << 1 | 1);
        let Some(&last) = self.verts.last() else {
            return false;
        };
        let mut p0 = last;
        let mut crossings = 0u32;
        for &p1 in &self.verts {
            if (p0[1] << 1 > yh) ^ (p1[1] << 1 > yh) {
                let right0 = p0[0] << 1 > xh;
                let right1 = p1[0] << 1 > xh;
                if right0 && right1 {
                    crossings += 1;
                } else if right0 || right1 {
                    // The edge straddles the point's column: which side of it is the point?
                    let (x0, y0) = (f64::from(p0[0]), f64::from(p0[1]));
                    let (x1, y1) = (f64::from(p1[0]), f64::from(p1[1]));
                    let side = (y0 - y) * (x1 - x) > (x0 - x) * (y1 - y);
                    crossings += u32::from((p1[1] > p0[1]) ^ side);
                }
            }
            p0 = p1;
        }
        crossings & 1 == 1
    }
}

/// Character offsets of one line: `spacing[i]` is the step from character i-1's origin
/// to character i's (entry 0 the line's indent; one entry more than characters).
fn uniform_spacing(line: &[u8], font: &Font) -> (Vec<i32>, i32) {
    let mut sp = Vec::with_capacity(line.len() + 1);
    sp.push(0);
    let mut width = 0;
    for &c in line {
        let step = if font.glyph(c).is_some() { CELL } else { 0 };
        width += step;
        sp.push(step);
    }
    (sp, width)
}

/// Characters packed by their extents with `cis` font units between them (RADIANCE's
/// `squeeztext`): exact spacing, words wherever they fall.
fn squeezed_spacing(line: &[u8], font: &Font, cis: i32) -> (Vec<i32>, i32) {
    let mut sp = vec![0i32; line.len() + 1];
    let mut k = 0usize; // next entry of `sp`
    let mut t = 0usize; // next character
                        // Leading characters without glyphs take no room.
    let mut g = None;
    while t < line.len() {
        t += 1;
        g = font.glyph(line[t - 1]);
        if g.is_some() {
            break;
        }
        sp[k] = 0;
        k += 1;
    }
    let half = cis / 2;
    let mut width = 0;
    sp[k] = half;
    while let Some(gl) = g {
        if gl.verts.is_empty() {
            width += sp[k];
            k += 1;
            sp[k] = font.mean_width;
        } else {
            sp[k] += half - gl.left;
            width += sp[k];
            k += 1;
            sp[k] = gl.right + half;
        }
        g = None;
        while t < line.len() {
            t += 1;
            g = font.glyph(line[t - 1]);
            if g.is_some() {
                break;
            }
            width += sp[k];
            k += 1;
            sp[k] = 0;
        }
    }
    sp[k] += half;
    width += sp[k];
    (sp, width)
}

/// Squeezed spacing stretched so that runs of characters up to a gap of more than
/// `min_indent` spaces keep the positions of a uniform grid of `mean width + cis` cells
/// (RADIANCE's `proptext`): right margins and indents stay put.
fn proportional_spacing(line: &[u8], font: &Font, cis: i32, min_indent: usize) -> (Vec<i32>, i32) {
    let (mut sp, _) = squeezed_spacing(line, font, cis);
    let is_space = |c: Option<&u8>| {
        c.and_then(|&c| font.glyph(c))
            .is_some_and(|g| g.verts.is_empty())
    };
    let mut width = sp[0];
    let mut s = 1usize; // entry of `sp` for character `t`
    let mut t = 0usize;
    while t < line.len() {
        let (mut len, mut alen) = (0i32, 0i32);
        let mut ns = s;
        let mut end = t;
        let mut tab = t;
        while end < line.len() {
            tab = end + 1;
            alen += sp[ns];
            ns += 1;
            if font.glyph(line[end]).is_some() {
                while is_space(line.get(tab)) {
                    alen += sp[ns];
                    ns += 1;
                    tab += 1;
                }
                len += (tab - end) as i32;
            }
            if min_indent > 0 && tab - end > min_indent {
                break;
            }
            end = tab;
        }
        len *= font.mean_width + cis;
        width += len;
        len -= alen;
        while s < ns {
            let share = len / (ns - s) as i32;
            sp[s] += share;
            s += 1;
            len -= share;
        }
        t = tab;
    }
    (sp, width)
}

#[derive(Debug)]
struct Line {
    chars: Vec<u8>,
    spacing: Vec<i32>,
    width: i32,
}

/// A text block laid out in a font: where its glyphs are.
#[derive(Debug)]
pub struct TextBlock {
    origin: DVec3,
    right: DVec3,
    down: DVec3,
    font: Arc<Font>,
    lines: Vec<Line>,
    /// Horizontal font units per unit of the right coordinate.
    units_per_cell: f64,
}

impl TextBlock {
    /// Lays out `lines` from the anchor `origin` with motion vectors `right` and `down`;
    /// `spacing` is the optional last real argument (`None`: uniform cells; positive:
    /// proportional; negative: squeezed).
    pub fn new(
        font: Arc<Font>,
        lines: Vec<Vec<u8>>,
        origin: DVec3,
        right: DVec3,
        down: DVec3,
        spacing: Option<f64>,
    ) -> Result<TextBlock, String> {
        let d_x_r = down.cross(right);
        let mut r = d_x_r.cross(down);
        let rr = r.dot(r);
        if rr <= FTINY * FTINY * FTINY * FTINY {
            return Err("illegal motion vector".into());
        }
        r *= down.dot(down) / rr;
        let mut d = right.cross(d_x_r);
        d *= right.dot(right) / d.dot(d);
        let cis = (spacing.unwrap_or(0.0) * 255.0) as i32;
        let lines = lines
            .into_iter()
            .map(|chars| {
                let (spacing, width) = match cis {
                    c if c < 0 => squeezed_spacing(&chars, &font, -c),
                    c if c > 0 => proportional_spacing(&chars, &font, c, 3),
                    _ => uniform_spacing(&chars, &font),
                };
                Line {
                    chars,
                    spacing,
                    width,
                }
            })
            .collect();
        // RADIANCE scales by the mean width whenever a spacing is given, even 0.
        let units_per_cell = match spacing {
            Some(s) => f64::from(font.mean_width) + 255.0 * s.abs(),
            None => 255.0,
        };
        Ok(TextBlock {
            origin,
            right: r,
            down: d,
            font,
            lines,
            units_per_cell,
        })
    }

    /// Whether `p` (pattern coordinates) lies inside a glyph of the text.
    pub fn contains(&self, p: DVec3) -> bool {
        let v = p - self.origin;
        let x = v.dot(self.right) * self.units_per_cell;
        let y = v.dot(self.down);
        if x < 0.0 || y < 0.0 || !(x < f64::from(i32::MAX) && y < f64::from(i32::MAX)) {
            return false;
        }
        let (mut h, row) = (x as i32, y as i32);
        let frac = x - f64::from(h);
        let gy = (f64::from(row + 1) - y) * 255.0;
        let Some(line) = self.lines.get(row as usize) else {
            return false;
        };
        if h >= line.width {
            return false;
        }
        for (i, &step) in line.spacing.iter().enumerate() {
            h -= step;
            if h < 0 {
                break;
            }
            if h < CELL {
                let glyph = line.chars.get(i).and_then(|&c| self.font.glyph(c));
                if glyph.is_some_and(|g| g.contains(f64::from(h) + frac, gy)) {
                    return true;
                }
            }
        }
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 'A' (65): a square 64..192 with a square hole 112..144, reached by a bridge along
    /// the diagonal that is walked both ways; 'I' (73): a bar 112..144 by 32..224; ' ' a
    /// space.
    const FONT: &str = "65 10  64 64 192 64 192 192 64 192 64 64  \
                        112 112 112 144 144 144 144 112 112 112\n\
                        73 4 112 32 144 32 144 224 112 224\n32 0\n";

    fn font() -> Arc<Font> {
        Arc::new(Font::parse(FONT, "test.fnt").unwrap())
    }

    #[test]
    fn font_reads_glyphs_and_mean_width() {
        let f = font();
        let a = f.glyph(b'A').unwrap();
        assert_eq!((a.left, a.right, a.bottom, a.top), (64, 192, 64, 192));
        // Mean of widths 128 (A) and 32 (I); the space has no extent.
        assert_eq!(f.mean_width, 80);
        assert!(f.glyph(b'B').is_none());
        for bad in ["0 0", "65 1 3", "65 1 3 256", "x", "65 0 65 0"] {
            assert!(Font::parse(bad, "bad.fnt").is_err(), "{bad}");
        }
    }

    #[test]
    fn glyph_inside_outside_and_hole() {
        let f = font();
        let a = f.glyph(b'A').unwrap();
        assert!(a.contains(80.5, 100.5));
        assert!(a.contains(100.5, 80.5));
        assert!(!a.contains(128.5, 128.5), "in the hole");
        assert!(!a.contains(30.0, 100.0));
        assert!(!a.contains(200.0, 100.0));
        assert!(a.contains(191.2, 191.9), "just inside the corner");
    }

    #[test]
    fn spacing_schemes_by_hand() {
        let f = font();
        // Uniform: every glyph one cell, unknown characters none.
        assert_eq!(uniform_spacing(b"AxI", &f), (vec![0, 255, 0, 255], 510));
        // Squeezed with cis 20 (half 10): A starts at 10 + 10 - 64 = -44 from the origin,
        // I follows A's right edge: 192 + 10 + 10 - 112 = 100; the tail 144 + 10 + 10;
        // the width is their sum.
        assert_eq!(squeezed_spacing(b"AI", &f, 20), (vec![-44, 100, 164], 220));
        // A space steps by the mean width.
        let (sp, _) = squeezed_spacing(b"A I", &f, 20);
        assert_eq!(sp, vec![-44, 202, 80 + 10 - 112, 144 + 10 + 10]);
    }

    #[test]
    fn block_locates_points_in_cells_and_lines() {
        // Anchor (0, 2, 0), cells 1 wide along x, lines 1 high downward (-y).
        let b = TextBlock::new(
            font(),
            vec![b"AI".to_vec(), b"I".to_vec()],
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::X,
            DVec3::NEG_Y,
            None,
        )
        .unwrap();
        // Line 0, cell 0 ('A'): font (x, y) = (255 * 0.3, 255 * (1 - 0.6)).
        assert!(b.contains(DVec3::new(0.3, 1.4, 0.0)));
        // The hole of 'A' at its centre.
        assert!(!b.contains(DVec3::new(0.5, 1.5, 0.0)));
        // Cell 1 ('I'): its bar at x 112..144 of 255, i.e. 1.44..1.56.
        assert!(b.contains(DVec3::new(1.5, 1.5, 0.0)));
        assert!(!b.contains(DVec3::new(1.3, 1.5, 0.0)));
        // Line 1 has only 'I'; past the line's end and outside the block: background.
        assert!(b.contains(DVec3::new(0.5, 0.5, 0.0)));
        assert!(!b.contains(DVec3::new(1.5, 0.5, 0.0)));
        assert!(!b.contains(DVec3::new(0.5, 2.5, 0.0)));
        assert!(!b.contains(DVec3::new(-0.5, 1.5, 0.0)));
        assert!(!b.contains(DVec3::new(0.5, -0.5, 0.0)));
        assert!(TextBlock::new(font(), vec![], DVec3::ZERO, DVec3::X, DVec3::X, None).is_err());
    }
}
