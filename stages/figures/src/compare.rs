//! Pixel-level comparison of two renderings of a figure, for review: both
//! SVGs are rasterised (resvg, with the report's bundled fonts so text
//! renders as in the PDF) and compared pixel by pixel.

use std::sync::{Arc, OnceLock};

use resvg::tiny_skia::{Pixmap, PremultipliedColorU8};
use resvg::usvg::{self, fontdb};

/// Pixels per SVG unit: figures are laid out in points, so 2 gives about
/// 144 dpi, enough to see a moved line or a changed label.
const SCALE: f32 = 2.0;

/// A channel difference at or below this (of 255) is antialiasing noise.
const NOISE: u8 = 8;

/// How two renderings differ.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PixelDiff {
    /// Size of the comparison raster (the larger of the two in each direction).
    pub width: u32,
    pub height: u32,
    /// Whether the two figures have different sizes.
    pub size_changed: bool,
    /// Pixels whose colour differs by more than the noise level.
    pub changed_pixels: u64,
    /// `changed_pixels` as a fraction of all pixels.
    pub changed_fraction: f64,
    /// Largest channel difference (0–255).
    pub max_delta: u8,
}

/// A comparison with its images (PNG): each side and the difference (the
/// head faded to grey, changed pixels in red).
pub struct Comparison {
    pub diff: PixelDiff,
    pub base_png: Vec<u8>,
    pub head_png: Vec<u8>,
    pub diff_png: Vec<u8>,
}

pub(crate) fn fonts() -> Arc<fontdb::Database> {
    static DB: OnceLock<Arc<fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = fontdb::Database::new();
        for font in typst_assets::fonts() {
            db.load_font_data(font.to_vec());
        }
        db.set_serif_family(crate::style::FONT);
        db.set_sans_serif_family(crate::style::FONT);
        Arc::new(db)
    })
    .clone()
}

/// Rasterise an SVG at [`SCALE`] on white.
pub fn rasterize(svg: &[u8]) -> Result<Pixmap, usvg::Error> {
    let opts = usvg::Options {
        fontdb: fonts(),
        font_family: crate::style::FONT.to_string(),
        ..Default::default()
    };
    let tree = usvg::Tree::from_data(svg, &opts)?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(SCALE)
        .ok_or(usvg::Error::InvalidSize)?;
    let mut pixmap = Pixmap::new(size.width(), size.height()).ok_or(usvg::Error::InvalidSize)?;
    pixmap.fill(resvg::tiny_skia::Color::WHITE);
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(SCALE, SCALE),
        &mut pixmap.as_mut(),
    );
    Ok(pixmap)
}

/// The RGB of pixel (x, y), white outside the image.
fn rgb(p: &Pixmap, x: u32, y: u32) -> [u8; 3] {
    if x >= p.width() || y >= p.height() {
        return [255; 3];
    }
    let c = p.pixel(x, y).map_or(
        PremultipliedColorU8::from_rgba(255, 255, 255, 255).unwrap(),
        |c| c,
    );
    let c = c.demultiply();
    [c.red(), c.green(), c.blue()]
}

/// Compare two rasters, returning the statistics and the difference image.
pub fn compare_pixmaps(a: &Pixmap, b: &Pixmap) -> (PixelDiff, Pixmap) {
    let (w, h) = (a.width().max(b.width()), a.height().max(b.height()));
    let mut out = Pixmap::new(w, h).expect("non-empty raster");
    let (mut changed, mut max_delta) = (0u64, 0u8);
    for y in 0..h {
        for x in 0..w {
            let (pa, pb) = (rgb(a, x, y), rgb(b, x, y));
            let delta = (0..3).map(|i| pa[i].abs_diff(pb[i])).max().unwrap_or(0);
            max_delta = max_delta.max(delta);
            let grey = (pb.iter().map(|&v| v as u32).sum::<u32>() / 3) as u8;
            let faded = 255 - (255 - grey) / 4;
            let px = if delta > NOISE {
                changed += 1;
                [220, 20, 60]
            } else {
                [faded; 3]
            };
            let i = (y * w + x) as usize * 4;
            out.data_mut()[i..i + 4].copy_from_slice(&[px[0], px[1], px[2], 255]);
        }
    }
    let diff = PixelDiff {
        width: w,
        height: h,
        size_changed: (a.width(), a.height()) != (b.width(), b.height()),
        changed_pixels: changed,
        changed_fraction: changed as f64 / (w as f64 * h as f64),
        max_delta,
    };
    (diff, out)
}

/// Rasterise and compare two SVGs.
pub fn compare_svgs(base: &[u8], head: &[u8]) -> Result<Comparison, usvg::Error> {
    let (a, b) = (rasterize(base)?, rasterize(head)?);
    let (diff, image) = compare_pixmaps(&a, &b);
    let png = |p: &Pixmap| p.encode_png().expect("PNG encoding of an in-memory raster");
    Ok(Comparison {
        diff,
        base_png: png(&a),
        head_png: png(&b),
        diff_png: png(&image),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn svg(x: f64, label: &str) -> Vec<u8> {
        format!(
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="200" height="100" viewBox="0 0 200 100">
<rect x="{x}" y="20" width="40" height="40" fill="blue"/>
<text x="10" y="90" font-family="{}" font-size="12">{label}</text></svg>"#,
            crate::style::FONT
        )
        .into_bytes()
    }

    #[test]
    fn identical_figures_have_no_changed_pixels() {
        let c = compare_svgs(&svg(20.0, "gain"), &svg(20.0, "gain")).unwrap();
        assert_eq!(c.diff.changed_pixels, 0);
        assert_eq!(c.diff.max_delta, 0);
        assert_eq!((c.diff.width, c.diff.height), (400, 200));
        assert!(!c.diff.size_changed);
    }

    /// Moving a 40-unit square by 10 units changes two 10 × 40 strips, i.e.
    /// 2 × (20 × 80) pixels at scale 2: 3200 of 80 000.
    #[test]
    fn a_moved_square_changes_exactly_its_strips() {
        let c = compare_svgs(&svg(20.0, "gain"), &svg(30.0, "gain")).unwrap();
        assert_eq!(c.diff.changed_pixels, 3200);
        assert!((c.diff.changed_fraction - 0.04).abs() < 1e-12);
        assert!(c.diff.max_delta > 200);
        assert!(c.diff_png.starts_with(b"\x89PNG"));
    }

    /// Text is rendered with the bundled fonts: a changed label shows.
    #[test]
    fn a_changed_label_is_seen() {
        let c = compare_svgs(&svg(20.0, "gain"), &svg(20.0, "phase")).unwrap();
        assert!(c.diff.changed_pixels > 50, "{:?}", c.diff);
    }

    #[test]
    fn a_malformed_svg_is_an_error() {
        assert!(compare_svgs(b"<svg", &svg(20.0, "gain")).is_err());
    }
}
