//! What a panel draws: series (line, step, points, band, polygon), their markers and legend
//! glyphs, the controllers' colours, decimation.

use super::*;

/// A point marker, drawn filled in the series' colour.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// ●
    Circle,
    /// ▲
    Triangle,
    /// ■
    Square,
    /// ◆
    Diamond,
    /// ✚
    Plus,
    /// ✖
    Cross,
}

impl Marker {
    /// Every marker, in the order controllers get them.
    pub const ALL: [Marker; 6] = [
        Marker::Circle,
        Marker::Triangle,
        Marker::Square,
        Marker::Diamond,
        Marker::Plus,
        Marker::Cross,
    ];

    /// The outline in pixels around the marked point.
    pub fn outline(self) -> Vec<(i32, i32)> {
        let ring = |n: usize, r: f64, turn: f64| -> Vec<(i32, i32)> {
            (0..n)
                .map(|k| {
                    let a = turn + std::f64::consts::TAU * k as f64 / n as f64;
                    ((r * a.cos()).round() as i32, (r * a.sin()).round() as i32)
                })
                .collect()
        };
        // a plus of arm half-width 2 and reach 6, turned by 45° for the cross
        let plus: [(f64, f64); 12] = [
            (2.0, 6.0),
            (2.0, 2.0),
            (6.0, 2.0),
            (6.0, -2.0),
            (2.0, -2.0),
            (2.0, -6.0),
            (-2.0, -6.0),
            (-2.0, -2.0),
            (-6.0, -2.0),
            (-6.0, 2.0),
            (-2.0, 2.0),
            (-2.0, 6.0),
        ];
        let turned = |a: f64| -> Vec<(i32, i32)> {
            plus.iter()
                .map(|&(x, y)| {
                    let (c, s) = (a.cos(), a.sin());
                    (
                        (c * x - s * y).round() as i32,
                        (s * x + c * y).round() as i32,
                    )
                })
                .collect()
        };
        match self {
            Marker::Circle => ring(16, 5.0, 0.0),
            Marker::Triangle => ring(3, 6.0, -std::f64::consts::FRAC_PI_2),
            Marker::Square => ring(4, 6.0, std::f64::consts::FRAC_PI_4),
            Marker::Diamond => ring(4, 6.5, 0.0),
            Marker::Plus => turned(0.0),
            Marker::Cross => turned(std::f64::consts::FRAC_PI_4),
        }
    }
}

/// How many markers a marked line carries (spread along it).
pub const MARKERS_PER_LINE: usize = 12;

/// A line series: a name, a colour and its points.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Line colour.
    pub color: RGBColor,
    /// Points (x, y).
    pub points: Vec<(f64, f64)>,
    /// Draw dashed.
    pub dashed: bool,
    /// The dash and the gap of a dashed line, in pixels.
    pub dash: (u32, u32),
    /// Draw as a step function (hold each value until the next x).
    pub step: bool,
    /// Draw as a filled polygon (translucent) instead of a line.
    pub fill: bool,
    /// A marker: at every point when `markers_only`, else [`MARKERS_PER_LINE`] of them spread
    /// along the line (staggered by the marker's kind, so that lines on top of each other
    /// still show each marker).
    pub marker: Option<Marker>,
    /// Only the markers, no line.
    pub markers_only: bool,
    /// Line width in pixels (1 for a noisy signal: plotters joins thick zigzags with
    /// spikes).
    pub width: u32,
}

impl Series {
    /// A solid line.
    pub fn line(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            color,
            points,
            dashed: false,
            dash: (8, 5),
            step: false,
            fill: false,
            marker: None,
            markers_only: false,
            width: 2,
        }
    }

    /// The same, `width` pixels wide.
    pub fn width(mut self, width: u32) -> Self {
        self.width = width;
        self
    }

    /// A filled, translucent polygon.
    pub fn polygon(name: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Self {
        Self {
            fill: true,
            ..Self::line(name, color, points)
        }
    }

    /// Markers at `points`, no line.
    pub fn points(name: &str, color: RGBColor, points: Vec<(f64, f64)>, m: Marker) -> Self {
        Self {
            marker: Some(m),
            markers_only: true,
            ..Self::line(name, color, points)
        }
    }

    /// The same, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same, dashed with this dash and gap (pixels).
    pub fn dash_pattern(mut self, dash: u32, gap: u32) -> Self {
        self.dashed = true;
        self.dash = (dash, gap);
        self
    }

    /// The same, with markers along the line.
    pub fn marked(mut self, m: Marker) -> Self {
        self.marker = Some(m);
        self
    }

    /// The same, as a zero-order-hold staircase.
    pub fn steps(mut self) -> Self {
        self.step = true;
        self
    }

    /// The points that carry a marker.
    pub fn marker_points(&self) -> Vec<(f64, f64)> {
        let Some(m) = self.marker else {
            return Vec::new();
        };
        if self.markers_only || self.points.len() <= MARKERS_PER_LINE {
            return self.points.clone();
        }
        let kind = Marker::ALL.iter().position(|&k| k == m).unwrap_or(0);
        let phase = (kind as f64 + 0.5) / Marker::ALL.len() as f64;
        let n = self.points.len();
        (0..MARKERS_PER_LINE)
            .map(|k| {
                let i = ((k as f64 + phase) / MARKERS_PER_LINE as f64 * n as f64) as usize;
                self.points[i.min(n - 1)]
            })
            .collect()
    }
}

/// The legend glyph of a series: its line as drawn (solid, or dashed with its pattern) and its
/// marker, or only the marker; 24 px wide from its anchor.
#[derive(Clone, Debug)]
pub struct LegendGlyph {
    pub(super) at: (i32, i32),
    pub(super) color: RGBColor,
    pub(super) width: u32,
    pub(super) segments: Vec<(i32, i32)>,
    pub(super) marker: Option<Marker>,
}

/// The width of a legend glyph.
pub const LEGEND_GLYPH_WIDTH: i32 = 24;

impl LegendGlyph {
    /// The glyph of `s` at `at`, its lines `width` px thick.
    pub fn of(s: &Series, at: (i32, i32), width: u32) -> Self {
        let len = LEGEND_GLYPH_WIDTH;
        let mut segments = Vec::new();
        if !s.markers_only {
            let (d, g) = if s.dashed {
                (s.dash.0.max(1) as i32, s.dash.1 as i32)
            } else {
                (len, 0)
            };
            let mut a = 0;
            while a < len {
                segments.push((a, (a + d).min(len)));
                a += d + g;
            }
        }
        Self {
            at,
            color: s.color,
            width,
            segments,
            marker: s.marker,
        }
    }

    /// The dashes drawn, as (from, to) offsets along the glyph.
    pub fn segments(&self) -> &[(i32, i32)] {
        &self.segments
    }
}

impl<'a> PointCollection<'a, (i32, i32)> for &'a LegendGlyph {
    type Point = &'a (i32, i32);
    type IntoIter = std::iter::Once<&'a (i32, i32)>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<DB: DrawingBackend> plotters::element::Drawable<DB> for LegendGlyph {
    fn draw<I: Iterator<Item = (i32, i32)>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let style = self.color.stroke_width(self.width);
        for &(a, b) in &self.segments {
            backend.draw_line((x + a, y), (x + b, y), &style)?;
        }
        if let Some(m) = self.marker {
            let c = LEGEND_GLYPH_WIDTH / 2;
            let pts = m.outline().into_iter().map(|(u, v)| (x + c + u, y + v));
            backend.fill_polygon(pts, &self.color.filled())?;
        }
        Ok(())
    }
}

/// Series colours: TSM red, ES-SOSMC blue, then a palette for peers.
pub fn controller_color(name: &str, index: usize) -> RGBColor {
    match name {
        "tsm" => RGBColor(214, 39, 40),
        "es-sosmc" => RGBColor(31, 119, 180),
        "sosmc" => RGBColor(44, 160, 44),
        "twisting" => RGBColor(255, 127, 14),
        "super-twisting" => RGBColor(148, 103, 189),
        "smc1" => RGBColor(140, 86, 75),
        "pd" => RGBColor(23, 190, 207),
        _ => [
            RGBColor(227, 119, 194),
            RGBColor(188, 189, 34),
            RGBColor(127, 127, 127),
        ][index % 3],
    }
}

/// Reduces `points` to at most about `max` points, keeping each bucket's min and max (the
/// envelope survives, so chattering and noise stay visible).
pub fn decimate(points: &[(f64, f64)], max: usize) -> Vec<(f64, f64)> {
    if points.len() <= max || max < 4 {
        return points.to_vec();
    }
    let bucket = points.len().div_ceil(max / 2);
    let mut out = Vec::with_capacity(max + 2);
    for chunk in points.chunks(bucket) {
        let (mut lo, mut hi) = (chunk[0], chunk[0]);
        for &p in chunk {
            if p.1 < lo.1 {
                lo = p;
            }
            if p.1 > hi.1 {
                hi = p;
            }
        }
        if lo.0 <= hi.0 {
            out.push(lo);
            out.push(hi);
        } else {
            out.push(hi);
            out.push(lo);
        }
    }
    out
}
