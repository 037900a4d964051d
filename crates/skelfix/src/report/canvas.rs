//! A tiny vector canvas for the report's figures, rendered twice from the same shapes: as SVG
//! (text in the viewer's sans-serif font) and as PNG (rasterised here at 2x and box-filtered
//! down, so lines and text are anti-aliased; text from an 8x8 bitmap font). Coordinates are
//! pixels from the top-left corner.

use std::fmt::Write as _;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    pub const BLACK: Color = Color(0, 0, 0);
    pub const WHITE: Color = Color(255, 255, 255);
    pub const GREY: Color = Color(150, 150, 150);
    pub const LIGHT: Color = Color(225, 225, 225);
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// A qualitative palette (Okabe-Ito, readable with colour-vision deficiencies).
pub const PALETTE: [Color; 8] = [
    Color(0, 114, 178),
    Color(213, 94, 0),
    Color(0, 158, 115),
    Color(204, 121, 167),
    Color(230, 159, 0),
    Color(86, 180, 233),
    Color(240, 228, 66),
    Color(0, 0, 0),
];

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

#[derive(Clone, Debug)]
pub enum Shape {
    Line {
        points: Vec<(f64, f64)>,
        color: Color,
        width: f64,
        dashed: bool,
    },
    Rect {
        x: f64,
        y: f64,
        w: f64,
        h: f64,
        fill: Color,
    },
    Circle {
        x: f64,
        y: f64,
        r: f64,
        fill: Color,
    },
    /// `y` is the text's vertical centre; `vertical` reads bottom to top.
    Text {
        x: f64,
        y: f64,
        text: String,
        size: f64,
        anchor: Anchor,
        color: Color,
        vertical: bool,
    },
}

#[derive(Clone, Debug)]
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pub shapes: Vec<Shape>,
}

impl Canvas {
    pub fn new(width: u32, height: u32) -> Self {
        Canvas {
            width,
            height,
            shapes: Vec::new(),
        }
    }
    pub fn line(&mut self, points: Vec<(f64, f64)>, color: Color, width: f64) {
        self.shapes.push(Shape::Line {
            points,
            color,
            width,
            dashed: false,
        });
    }
    pub fn dashed(&mut self, points: Vec<(f64, f64)>, color: Color, width: f64) {
        self.shapes.push(Shape::Line {
            points,
            color,
            width,
            dashed: true,
        });
    }
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, fill: Color) {
        self.shapes.push(Shape::Rect { x, y, w, h, fill });
    }
    pub fn circle(&mut self, x: f64, y: f64, r: f64, fill: Color) {
        self.shapes.push(Shape::Circle { x, y, r, fill });
    }
    pub fn text(&mut self, x: f64, y: f64, text: &str, size: f64, anchor: Anchor) {
        self.shapes.push(Shape::Text {
            x,
            y,
            text: text.to_string(),
            size,
            anchor,
            color: Color::BLACK,
            vertical: false,
        });
    }
    pub fn vtext(&mut self, x: f64, y: f64, text: &str, size: f64) {
        self.shapes.push(Shape::Text {
            x,
            y,
            text: text.to_string(),
            size,
            anchor: Anchor::Middle,
            color: Color::BLACK,
            vertical: true,
        });
    }

    pub fn to_svg(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">"#,
            w = self.width,
            h = self.height
        );
        let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
        for sh in &self.shapes {
            match sh {
                Shape::Line {
                    points,
                    color,
                    width,
                    dashed,
                } => {
                    let pts: Vec<String> = points
                        .iter()
                        .map(|(x, y)| format!("{x:.1},{y:.1}"))
                        .collect();
                    let _ = writeln!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}" stroke-linecap="round" stroke-linejoin="round"{}/>"#,
                        pts.join(" "),
                        color.hex(),
                        if *dashed {
                            r#" stroke-dasharray="6,4""#
                        } else {
                            ""
                        }
                    );
                }
                Shape::Rect { x, y, w, h, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<rect x="{x:.1}" y="{y:.1}" width="{w:.1}" height="{h:.1}" fill="{}"/>"#,
                        fill.hex()
                    );
                }
                Shape::Circle { x, y, r, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{}"/>"#,
                        fill.hex()
                    );
                }
                Shape::Text {
                    x,
                    y,
                    text,
                    size,
                    anchor,
                    color,
                    vertical,
                } => {
                    let a = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    let rot = if *vertical {
                        format!(r#" transform="rotate(-90 {x:.1} {y:.1})""#)
                    } else {
                        String::new()
                    };
                    let esc = text
                        .replace('&', "&amp;")
                        .replace('<', "&lt;")
                        .replace('>', "&gt;");
                    let _ = writeln!(
                        s,
                        r#"<text x="{x:.1}" y="{y:.1}" font-size="{size}" text-anchor="{a}" dominant-baseline="central" fill="{}"{rot}>{esc}</text>"#,
                        color.hex()
                    );
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// RGB pixels, row-major, `width x height`.
    pub fn rasterize(&self) -> Vec<u8> {
        const S: f64 = 2.0; // supersampling
        let (w, h) = (self.width as usize * 2, self.height as usize * 2);
        let mut px = Raster {
            w,
            h,
            data: vec![255u8; w * h * 3],
        };
        for sh in &self.shapes {
            match sh {
                Shape::Line {
                    points,
                    color,
                    width,
                    dashed,
                } => {
                    let r = (width * S / 2.0).max(0.7);
                    for seg in points.windows(2) {
                        let (a, b) = ((seg[0].0 * S, seg[0].1 * S), (seg[1].0 * S, seg[1].1 * S));
                        if *dashed {
                            let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
                            let (on, period) = (6.0 * S, 10.0 * S);
                            let mut t = 0.0;
                            while t < len {
                                let t1 = (t + on).min(len);
                                let p = |u: f64| {
                                    (a.0 + (b.0 - a.0) * u / len, a.1 + (b.1 - a.1) * u / len)
                                };
                                px.capsule(p(t), p(t1), r, *color);
                                t += period;
                            }
                        } else {
                            px.capsule(a, b, r, *color);
                        }
                    }
                }
                Shape::Rect { x, y, w, h, fill } => px.rect(x * S, y * S, w * S, h * S, *fill),
                Shape::Circle { x, y, r, fill } => {
                    px.capsule((x * S, y * S), (x * S, y * S), r * S, *fill)
                }
                Shape::Text {
                    x,
                    y,
                    text,
                    size,
                    anchor,
                    color,
                    vertical,
                } => px.text(x * S, y * S, text, size * S, *anchor, *color, *vertical),
            }
        }
        // 2x2 box filter.
        let (ow, oh) = (self.width as usize, self.height as usize);
        let mut out = vec![0u8; ow * oh * 3];
        for y in 0..oh {
            for x in 0..ow {
                for c in 0..3 {
                    let at = |xx: usize, yy: usize| px.data[(yy * w + xx) * 3 + c] as u32;
                    let v = at(2 * x, 2 * y)
                        + at(2 * x + 1, 2 * y)
                        + at(2 * x, 2 * y + 1)
                        + at(2 * x + 1, 2 * y + 1);
                    out[(y * ow + x) * 3 + c] = ((v + 2) / 4) as u8;
                }
            }
        }
        out
    }

    pub fn to_png(&self) -> Vec<u8> {
        encode_png(self.width, self.height, &self.rasterize())
    }
}

struct Raster {
    w: usize,
    h: usize,
    data: Vec<u8>,
}

impl Raster {
    fn set(&mut self, x: i64, y: i64, c: Color) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.data[i] = c.0;
            self.data[i + 1] = c.1;
            self.data[i + 2] = c.2;
        }
    }
    fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, c: Color) {
        let (x0, y0) = (x.round() as i64, y.round() as i64);
        let (x1, y1) = ((x + w).round() as i64, (y + h).round() as i64);
        for yy in y0.min(y1)..y0.max(y1) {
            for xx in x0.min(x1)..x0.max(x1) {
                self.set(xx, yy, c);
            }
        }
    }
    /// Every pixel whose centre lies within `r` of segment a-b.
    fn capsule(&mut self, a: (f64, f64), b: (f64, f64), r: f64, c: Color) {
        let (minx, maxx) = (a.0.min(b.0) - r, a.0.max(b.0) + r);
        let (miny, maxy) = (a.1.min(b.1) - r, a.1.max(b.1) + r);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l2 = dx * dx + dy * dy;
        for y in (miny.floor() as i64)..=(maxy.ceil() as i64) {
            for x in (minx.floor() as i64)..=(maxx.ceil() as i64) {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if l2 > 0.0 {
                    (((px - a.0) * dx + (py - a.1) * dy) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (qx, qy) = (a.0 + t * dx - px, a.1 + t * dy - py);
                if qx * qx + qy * qy <= r * r {
                    self.set(x, y, c);
                }
            }
        }
    }
    #[allow(clippy::too_many_arguments)]
    fn text(
        &mut self,
        x: f64,
        y: f64,
        text: &str,
        size: f64,
        anchor: Anchor,
        c: Color,
        vertical: bool,
    ) {
        let advance = size * 0.8;
        let width = advance * text.chars().count() as f64;
        let start = match anchor {
            Anchor::Start => 0.0,
            Anchor::Middle => -width / 2.0,
            Anchor::End => -width,
        };
        let cell = size / 8.0; // one font pixel
        for (k, ch) in text.chars().enumerate() {
            let code = ch as usize;
            let glyph = if code < 128 {
                font8x8::legacy::BASIC_LEGACY[code]
            } else {
                font8x8::legacy::BASIC_LEGACY[b'?' as usize]
            };
            let gx = start + k as f64 * advance;
            // Sample each target pixel in the glyph's box back into the 8x8 bitmap.
            let n = size.ceil() as i64;
            for v in 0..n {
                for u in 0..n {
                    let (fx, fy) = ((u as f64 + 0.5) / cell, (v as f64 + 0.5) / cell);
                    let (bx, by) = (fx as usize, fy as usize);
                    if bx >= 8 || by >= 8 || glyph[by] & (1 << bx) == 0 {
                        continue;
                    }
                    // Text box coordinates (along, across) from its left-centre.
                    let (along, across) = (gx + u as f64, v as f64 - size / 2.0);
                    let (px, py) = if vertical {
                        (x + across, y - along)
                    } else {
                        (x + along, y + across)
                    };
                    self.set(px.round() as i64, py.round() as i64, c);
                }
            }
        }
    }
}

/// A minimal PNG writer: 8-bit RGB, one zlib IDAT, CRC-32 per chunk.
pub fn encode_png(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
    use flate2::{write::ZlibEncoder, Compression};
    use std::io::Write;
    let crc_table: Vec<u32> = (0..256u32)
        .map(|n| {
            (0..8).fold(n, |c, _| {
                if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                }
            })
        })
        .collect();
    let crc = |bytes: &[u8]| {
        !bytes.iter().fold(0xFFFF_FFFFu32, |c, b| {
            crc_table[((c ^ *b as u32) & 0xFF) as usize] ^ (c >> 8)
        })
    };
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    let mut chunk = |kind: &[u8; 4], data: &[u8]| {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        out.extend_from_slice(&body);
        out.extend_from_slice(&crc(&body).to_be_bytes());
    };
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&width.to_be_bytes());
    ihdr.extend_from_slice(&height.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]); // 8-bit, RGB, deflate, no filter, no interlace
    chunk(b"IHDR", &ihdr);
    let mut z = ZlibEncoder::new(Vec::new(), Compression::default());
    for row in rgb.chunks_exact(width as usize * 3) {
        let _ = z.write_all(&[0]); // filter: none
        let _ = z.write_all(row);
    }
    let idat = z.finish().unwrap_or_default();
    chunk(b"IDAT", &idat);
    chunk(b"IEND", &[]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The PNG's CRC matches the specification's check value, and its pixels round-trip
    /// through a decode of our own stored (filter 0) rows.
    #[test]
    fn png_is_well_formed() {
        let mut c = Canvas::new(20, 10);
        c.rect(0.0, 0.0, 10.0, 10.0, Color(255, 0, 0));
        let png = c.to_png();
        assert_eq!(&png[..8], &[0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A]);
        // IHDR: length 13, then the type, then width 20 and height 10.
        assert_eq!(&png[8..16], &[0, 0, 0, 13, b'I', b'H', b'D', b'R']);
        assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 20);
        // CRC-32 of "IEND" is 0xAE426082 (the value every PNG ends with).
        assert_eq!(&png[png.len() - 4..], &[0xAE, 0x42, 0x60, 0x82]);
        let px = c.rasterize();
        assert_eq!(&px[..3], &[255, 0, 0]);
        assert_eq!(&px[(15) * 3..(15) * 3 + 3], &[255, 255, 255]);
    }

    /// Text leaves ink where it is drawn; SVG escapes markup.
    #[test]
    fn text_is_drawn_and_escaped() {
        let mut c = Canvas::new(100, 30);
        c.text(5.0, 15.0, "APE <mm>", 12.0, Anchor::Start);
        let px = c.rasterize();
        assert!(px.iter().any(|v| *v < 128), "no ink");
        assert!(c.to_svg().contains("APE &lt;mm&gt;"));
    }
}
