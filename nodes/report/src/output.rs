//! Rendering a figure with plotters to a PNG or an SVG file (by the file's extension),
//! or to an RGB raster for tests. Text is set in the DejaVu Sans bundled with the
//! crate, so a report looks the same on every machine; camera frames are rasters
//! under the drawing (blitted in a PNG, embedded as PNG images in an SVG).

use base64::Engine;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Once;

pub type Rgb = [u8; 3];

/// The font every figure uses, under plotters' "sans-serif" family.
pub const FONT: &str = "sans-serif";
static DEJAVU_SANS: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");

/// Why a figure could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    #[error("{0}: a figure is written as .png or .svg (name the file so)")]
    Format(PathBuf),
    #[error("drawing the figure: {0}")]
    Draw(String),
    #[error("writing {path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("encoding {path}: {source}")]
    Png {
        path: PathBuf,
        #[source]
        source: png::EncodingError,
    },
}

/// An RGB image placed on a figure: `rgb` is `width` x `height` px, shown in the box
/// at `at` of `size` px.
pub struct Placed<'a> {
    pub at: (i32, i32),
    pub size: (u32, u32),
    pub width: u32,
    pub height: u32,
    pub rgb: &'a [u8],
}

/// Something drawn: its size, the rasters under it, and the drawing itself (on a
/// white ground the writer lays first).
pub trait Figure {
    /// Width and height, px.
    fn size(&self) -> (u32, u32);

    /// Images under the drawing.
    fn images(&self) -> Vec<Placed<'_>> {
        Vec::new()
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// A plotters error as words (its backends' error types differ).
pub fn words<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> String {
    e.to_string()
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled file is a valid TrueType font; a failure would show as missing
        // text, which the figure tests catch.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, DEJAVU_SANS);
    });
}

/// An RGB raster of a figure.
pub struct Raster {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<u8>,
}

impl Raster {
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgb> {
        (x < self.width && y < self.height).then(|| {
            let i = ((y * self.width + x) * 3) as usize;
            [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
        })
    }

    /// How many pixels are exactly `c`.
    pub fn count(&self, c: Rgb) -> usize {
        self.rgb.chunks_exact(3).filter(|p| *p == c).count()
    }

    /// The raster as an 8-bit RGB PNG.
    pub fn png(&self) -> Result<Vec<u8>, png::EncodingError> {
        encode_png(self.width, self.height, &self.rgb)
    }
}

fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(BufWriter::new(&mut out), width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(out)
}

/// `rgb` (`w` x `h` px) scaled to `bw` x `bh` px by nearest neighbour.
fn scaled(rgb: &[u8], (w, h): (u32, u32), (bw, bh): (u32, u32)) -> Vec<u8> {
    let mut out = Vec::with_capacity((bw * bh * 3) as usize);
    for by in 0..bh {
        let sy = by * h / bh;
        for bx in 0..bw {
            let i = ((sy * w + bx * w / bw) * 3) as usize;
            out.extend_from_slice(&rgb[i..i + 3]);
        }
    }
    out
}

/// Images whose buffer does not hold their size are left out.
fn whole<'a>(images: Vec<Placed<'a>>) -> impl Iterator<Item = Placed<'a>> {
    images.into_iter().filter(|p| {
        p.width > 0
            && p.height > 0
            && p.size.0 > 0
            && p.size.1 > 0
            && p.rgb.len() >= (p.width * p.height * 3) as usize
    })
}

/// The figure as an RGB raster.
pub fn raster(fig: &impl Figure) -> Result<Raster, OutputError> {
    register_font();
    let (width, height) = fig.size();
    let mut rgb = vec![255u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        for p in whole(fig.images()) {
            let buf = scaled(p.rgb, (p.width, p.height), p.size);
            let image = BitMapElement::<_>::with_owned_buffer(p.at, p.size, buf)
                .ok_or_else(|| OutputError::Draw("an image of the wrong size".into()))?;
            root.draw(&image).map_err(|e| OutputError::Draw(words(e)))?;
        }
        fig.draw(&root).map_err(OutputError::Draw)?;
        root.present().map_err(|e| OutputError::Draw(words(e)))?;
    }
    Ok(Raster { width, height, rgb })
}

/// The figure as an SVG document.
pub fn svg(fig: &impl Figure) -> Result<String, OutputError> {
    register_font();
    let (width, height) = fig.size();
    let mut drawn = String::new();
    {
        let root = SVGBackend::with_string(&mut drawn, (width, height)).into_drawing_area();
        fig.draw(&root).map_err(OutputError::Draw)?;
        root.present().map_err(|e| OutputError::Draw(words(e)))?;
    }
    // The ground and the images go first, under what plotters drew.
    let mut under =
        format!(r##"<rect x="0" y="0" width="{width}" height="{height}" fill="#FFFFFF"/>"##);
    for p in whole(fig.images()) {
        let png = encode_png(p.width, p.height, p.rgb)
            .map_err(|e| OutputError::Draw(format!("encoding an image: {e}")))?;
        under.push_str(&format!(
            r#"<image x="{}" y="{}" width="{}" height="{}" preserveAspectRatio="none" href="data:image/png;base64,{}"/>"#,
            p.at.0,
            p.at.1,
            p.size.0,
            p.size.1,
            base64::engine::general_purpose::STANDARD.encode(png)
        ));
    }
    let body = drawn
        .find("<svg")
        .and_then(|i| drawn[i..].find('>').map(|j| i + j + 1))
        .ok_or_else(|| OutputError::Draw("plotters wrote no <svg> element".into()))?;
    drawn.insert_str(body, &under);
    Ok(drawn)
}

/// Writes the figure to `path`: a PNG or an SVG by its extension.
pub fn write(fig: &impl Figure, path: &Path) -> Result<(), OutputError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("png") => raster(fig)?.png().map_err(|source| OutputError::Png {
            path: path.to_owned(),
            source,
        })?,
        Some("svg") => svg(fig)?.into_bytes(),
        _ => return Err(OutputError::Format(path.to_owned())),
    };
    std::fs::write(path, bytes).map_err(|source| OutputError::Io {
        path: path.to_owned(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Square;

    impl Figure for Square {
        fn size(&self) -> (u32, u32) {
            (40, 30)
        }
        fn images(&self) -> Vec<Placed<'_>> {
            static BLUE: [u8; 6] = [0, 0, 255, 0, 0, 255];
            vec![Placed {
                at: (30, 20),
                size: (4, 4),
                width: 2,
                height: 1,
                rgb: &BLUE,
            }]
        }
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
            root.draw(&Rectangle::new([(2, 2), (11, 11)], RED.filled()))
                .map_err(words)?;
            root.draw(&Text::new("x", (20, 5), (FONT, 14)))
                .map_err(words)
        }
    }

    #[test]
    fn a_raster_holds_the_drawing_the_images_and_text() {
        let r = raster(&Square).unwrap();
        assert_eq!(
            r.count([255, 0, 0]),
            81,
            "the square from (2, 2) to (11, 11) px, its far edges open"
        );
        assert_eq!(r.count([0, 0, 255]), 16, "the image scaled to 4 x 4 px");
        assert_eq!(r.pixel(0, 0), Some([255, 255, 255]));
        let ink = (18..32)
            .flat_map(|x| (3..22).map(move |y| (x, y)))
            .filter(|&(x, y)| r.pixel(x, y).is_some_and(|p| p[0] < 128))
            .count();
        assert!(ink > 5, "the font drew the text ({ink} dark pixels)");
    }

    #[test]
    fn an_svg_puts_ground_and_images_under_the_drawing() {
        let s = svg(&Square).unwrap();
        let (ground, image, square) = (
            s.find("fill=\"#FFFFFF\"").unwrap(),
            s.find("<image").unwrap(),
            s.find("<rect x=\"2\"").unwrap(),
        );
        assert!(ground < image && image < square, "{s}");
        assert!(
            s.contains("data:image/png;base64,iVBORw0KGgo"),
            "a PNG image"
        );
    }

    #[test]
    fn a_file_needs_a_known_extension() {
        let e = write(&Square, Path::new("/tmp/figure.jpg")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "/tmp/figure.jpg: a figure is written as .png or .svg (name the file so)"
        );
    }
}
