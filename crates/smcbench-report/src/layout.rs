//! Figure geometry as data: the rectangles (in pixels) that the drawing code fills, computed
//! before anything is drawn, by pure functions. The drawing routines of [`crate::plot`] place
//! every title, legend and colour bar where these functions say, and check that plotters'
//! plotting area is the rectangle computed here, so a test of the layout tests the figure.

use std::borrow::Cow;

use crate::escape::visible;
use crate::glyph::pen_positions;

/// A rectangle in pixels: x0 ≤ x < x1, y0 ≤ y < y1.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// Left edge.
    pub x0: i32,
    /// Top edge.
    pub y0: i32,
    /// Right edge (exclusive).
    pub x1: i32,
    /// Bottom edge (exclusive).
    pub y1: i32,
}

impl Rect {
    /// The rectangle from (x0, y0) to (x1, y1).
    pub fn new(x0: i32, y0: i32, x1: i32, y1: i32) -> Self {
        Self { x0, y0, x1, y1 }
    }

    /// Width in pixels.
    pub fn width(&self) -> i32 {
        self.x1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> i32 {
        self.y1 - self.y0
    }

    /// `p` lies inside.
    pub fn contains(&self, (x, y): (i32, i32)) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    /// Every pixel of `self` lies in `outer`.
    pub fn within(&self, outer: &Rect) -> bool {
        self.x0 >= outer.x0 && self.y0 >= outer.y0 && self.x1 <= outer.x1 && self.y1 <= outer.y1
    }

    /// The two share a pixel.
    pub fn overlaps(&self, o: &Rect) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// The advance of `text` at `size` px, as drawn (after the escaping stand-ins).
pub fn text_width(text: &str, size: f64) -> i32 {
    let shown: Cow<str> = visible(text);
    pen_positions(&shown, size).1.ceil() as i32
}

/// The smallest font size a title is shrunk to.
pub const MIN_TEXT_SIZE: f64 = 12.0;

/// The most lines a title is wrapped onto before its font shrinks.
pub const MAX_TITLE_LINES: usize = 2;

/// A line of text and the box it takes (its advance wide, its size high).
#[derive(Clone, Debug, PartialEq)]
pub struct TextLine {
    /// The text.
    pub text: String,
    /// Its box; drawn centred on the box's middle, from its top.
    pub rect: Rect,
}

/// Lines of centred text at one size.
#[derive(Clone, Debug, PartialEq)]
pub struct TextBlock {
    /// Font size in pixels.
    pub size: f64,
    /// The lines, top to bottom.
    pub lines: Vec<TextLine>,
    /// The bottom of the block (its top when empty).
    pub bottom: i32,
}

fn wrap(text: &str, size: f64, width: i32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in text.split(' ') {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if cur.is_empty() || text_width(&cand, size) <= width {
            cur = cand;
        } else {
            lines.push(std::mem::take(&mut cur));
            cur = word.to_string();
        }
    }
    lines.push(cur);
    lines
}

/// `text` cut into lines at characters, each at most `width` wide (a line holds one
/// character at least).
fn cut(text: &str, size: f64, width: i32) -> Vec<String> {
    let mut lines = Vec::new();
    let mut cur = String::new();
    for c in text.chars() {
        let mut cand = cur.clone();
        cand.push(c);
        if !cur.is_empty() && text_width(&cand, size) > width {
            lines.push(std::mem::replace(&mut cur, c.to_string()));
        } else {
            cur = cand;
        }
    }
    lines.push(cur);
    lines
}

/// `text` centred on `cx` from `top`, at most `width` wide: on one line at `size` when it
/// fits, else wrapped at spaces onto at most [`MAX_TITLE_LINES`] lines, the size shrinking
/// (down to [`MIN_TEXT_SIZE`]) until every line fits; at the smallest size a text that still
/// does not fit is cut at characters.
pub fn fit_text(text: &str, cx: i32, top: i32, width: i32, size: f64) -> TextBlock {
    let width = width.max(1);
    let mut s = size.max(MIN_TEXT_SIZE);
    let lines = loop {
        let lines = wrap(text, s, width);
        if lines.len() <= MAX_TITLE_LINES && lines.iter().all(|l| text_width(l, s) <= width) {
            break lines;
        }
        if s <= MIN_TEXT_SIZE {
            break cut(text, s, width);
        }
        s = (s - 1.0).max(MIN_TEXT_SIZE);
    };
    block(lines, s, cx, top)
}

fn block(lines: Vec<String>, size: f64, cx: i32, top: i32) -> TextBlock {
    if lines.iter().all(|l| l.is_empty()) {
        return TextBlock {
            size,
            lines: Vec::new(),
            bottom: top,
        };
    }
    let step = (size * 1.2).ceil() as i32;
    let h = size.ceil() as i32;
    let lines: Vec<TextLine> = lines
        .into_iter()
        .enumerate()
        .map(|(i, text)| {
            let w = text_width(&text, size);
            let y0 = top + i as i32 * step;
            TextLine {
                rect: Rect::new(cx - w / 2, y0, cx - w / 2 + w, y0 + h),
                text,
            }
        })
        .collect();
    let bottom = lines.last().map_or(top, |l| l.rect.y1);
    TextBlock {
        size,
        lines,
        bottom,
    }
}

/// Font size of legend text.
pub const LEGEND_FONT: f64 = 15.0;
/// Height of a legend row.
pub const LEGEND_ROW: i32 = 20;
/// Padding inside the legend box.
pub const LEGEND_PAD: i32 = 6;
/// Width of a legend entry's swatch (its line, marker or patch).
pub const SWATCH: i32 = 24;
/// Gap between a swatch and its text.
pub const SWATCH_GAP: i32 = 6;

/// A legend box and where its entries go.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendBox {
    /// The box (background and border).
    pub rect: Rect,
    /// Per entry: the left end of its swatch, at the row's vertical centre; its text starts
    /// [`SWATCH`] + [`SWATCH_GAP`] to the right.
    pub anchors: Vec<(i32, i32)>,
}

impl LegendBox {
    /// The box moved so that its top left corner is (x, y).
    pub fn moved_to(&self, x: i32, y: i32) -> Self {
        let (dx, dy) = (x - self.rect.x0, y - self.rect.y0);
        Self {
            rect: Rect::new(x, y, self.rect.x1 + dx, self.rect.y1 + dy),
            anchors: self
                .anchors
                .iter()
                .map(|&(a, b)| (a + dx, b + dy))
                .collect(),
        }
    }
}

fn entry_width(label: &str) -> i32 {
    SWATCH + SWATCH_GAP + text_width(label, LEGEND_FONT)
}

/// `labels` in `columns` columns (filled top to bottom, then left to right), the box's top
/// left corner at the origin.
pub fn legend_columns(labels: &[String], columns: usize) -> LegendBox {
    let columns = columns.clamp(1, labels.len().max(1));
    let rows = labels.len().div_ceil(columns).max(1);
    let mut anchors = Vec::with_capacity(labels.len());
    let mut x = LEGEND_PAD;
    for col in labels.chunks(rows) {
        let w = col.iter().map(|l| entry_width(l)).max().unwrap_or(0);
        for (r, _) in col.iter().enumerate() {
            anchors.push((x, LEGEND_PAD / 2 + LEGEND_ROW / 2 + r as i32 * LEGEND_ROW));
        }
        x += w + 2 * LEGEND_PAD;
    }
    let w = x - LEGEND_PAD;
    let h = rows as i32 * LEGEND_ROW + LEGEND_PAD;
    LegendBox {
        rect: Rect::new(0, 0, w, h),
        anchors,
    }
}

/// `labels` flowed left to right in rows at most `width` wide, the box's top left corner at
/// the origin.
pub fn legend_flow(labels: &[String], width: i32) -> LegendBox {
    let gap = 3 * LEGEND_PAD;
    let mut anchors = Vec::with_capacity(labels.len());
    let (mut x, mut row, mut widest) = (LEGEND_PAD, 0, 0);
    for l in labels {
        let w = entry_width(l);
        if x > LEGEND_PAD && x + w + LEGEND_PAD > width {
            x = LEGEND_PAD;
            row += 1;
        }
        anchors.push((x, LEGEND_PAD / 2 + LEGEND_ROW / 2 + row * LEGEND_ROW));
        widest = widest.max(x + w + LEGEND_PAD);
        x += w + gap;
    }
    let rows = if labels.is_empty() { 0 } else { row + 1 };
    LegendBox {
        rect: Rect::new(0, 0, widest, rows * LEGEND_ROW + LEGEND_PAD),
        anchors,
    }
}

/// A place for a legend inside the plotting area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Corner {
    /// Top left.
    UpperLeft,
    /// Top centre.
    UpperMiddle,
    /// Top right.
    UpperRight,
    /// Bottom left.
    LowerLeft,
    /// Bottom centre.
    LowerMiddle,
    /// Bottom right.
    LowerRight,
}

impl Corner {
    /// Every place, in the order ties are broken (after the preferred one).
    pub const ALL: [Corner; 6] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
        Corner::UpperMiddle,
        Corner::LowerMiddle,
    ];
}

/// The distance of an inside legend from the plotting area's edges.
pub const LEGEND_INSET: i32 = 8;

/// The box of `size` at corner `c` of `plot`.
pub fn corner_rect(plot: Rect, (w, h): (i32, i32), c: Corner) -> Rect {
    let i = LEGEND_INSET;
    let x = match c {
        Corner::UpperLeft | Corner::LowerLeft => plot.x0 + i,
        Corner::UpperRight | Corner::LowerRight => plot.x1 - i - w,
        Corner::UpperMiddle | Corner::LowerMiddle => (plot.x0 + plot.x1 - w) / 2,
    };
    let y = match c {
        Corner::UpperLeft | Corner::UpperRight | Corner::UpperMiddle => plot.y0 + i,
        _ => plot.y1 - i - h,
    };
    Rect::new(x, y, x + w, y + h)
}

/// How many of `pts` lie inside `r`.
pub fn count_inside(r: &Rect, pts: &[(i32, i32)]) -> usize {
    pts.iter().filter(|&&p| r.contains(p)).count()
}

/// The place in `plot` where a box of `size` covers the fewest of `pts` (data points in
/// pixels), with that count; ties go to `preferred`, then in the order of [`Corner::ALL`].
/// `None` when the box does not fit in `plot`.
pub fn emptiest_corner(
    plot: Rect,
    size: (i32, i32),
    pts: &[(i32, i32)],
    preferred: Corner,
) -> Option<(Corner, Rect, usize)> {
    if size.0 + 2 * LEGEND_INSET > plot.width() || size.1 + 2 * LEGEND_INSET > plot.height() {
        return None;
    }
    std::iter::once(preferred)
        .chain(Corner::ALL.into_iter().filter(|&c| c != preferred))
        .map(|c| {
            let r = corner_rect(plot, size, c);
            (c, r, count_inside(&r, pts))
        })
        .min_by_key(|t| t.2)
}

/// Where value `v` of the axis range `(lo, hi)` lands between pixels `limit` (from the
/// pixel of `lo` to that of `hi`): plotters' own mapping of an `f64` axis.
pub fn map_axis(v: f64, (lo, hi): (f64, f64), limit: (i32, i32)) -> i32 {
    if hi == lo {
        return (limit.1 - limit.0) / 2;
    }
    let logic = (v - lo) / (hi - lo);
    let len = limit.1 - limit.0;
    if len == 0 {
        return limit.1;
    }
    if logic.is_infinite() {
        return if logic.is_sign_positive() {
            limit.1
        } else {
            limit.0
        };
    }
    if len > 0 {
        limit.0 + (len as f64 * logic + 1e-3).floor() as i32
    } else {
        limit.0 + (len as f64 * logic - 1e-3).ceil() as i32
    }
}

/// Maps data coordinates to the pixels of a plotting area.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mapping {
    /// The plotting area.
    pub plot: Rect,
    /// The x range.
    pub x: (f64, f64),
    /// The y range.
    pub y: (f64, f64),
}

impl Mapping {
    /// The pixel of (x, y), as plotters draws it (`None` for a non-finite point).
    pub fn pixel(&self, (x, y): (f64, f64)) -> Option<(i32, i32)> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        // held a range beyond the axes, as the drawing holds them
        let (wx, wy) = (self.x.1 - self.x.0, self.y.1 - self.y.0);
        let x = x.clamp(self.x.0 - wx, self.x.1 + wx);
        let y = y.clamp(self.y.0 - wy, self.y.1 + wy);
        Some((
            map_axis(x, self.x, (self.plot.x0, self.plot.x1 - 1)),
            map_axis(y, self.y, (self.plot.y1 - 1, self.plot.y0)),
        ))
    }
}

/// The pixels along the polyline through `pts` (pixels), every `step` px or closer, that lie
/// in `clip`.
pub fn along(pts: &[(i32, i32)], step: f64, clip: &Rect) -> Vec<(i32, i32)> {
    let mut out = Vec::new();
    if let Some(&p) = pts.first() {
        if clip.contains(p) {
            out.push(p);
        }
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        // a segment wholly on one side of the clip box adds nothing
        if (a.0 < clip.x0 && b.0 < clip.x0)
            || (a.0 >= clip.x1 && b.0 >= clip.x1)
            || (a.1 < clip.y0 && b.1 < clip.y0)
            || (a.1 >= clip.y1 && b.1 >= clip.y1)
        {
            continue;
        }
        let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
        let n = ((dx.hypot(dy) / step).ceil() as usize).clamp(1, 4096);
        for k in 1..=n {
            let t = k as f64 / n as f64;
            let p = (
                (f64::from(a.0) + t * dx).round() as i32,
                (f64::from(a.1) + t * dy).round() as i32,
            );
            if clip.contains(p) {
                out.push(p);
            }
        }
    }
    out
}

/// The pixels of a grid of pitch `step` inside the polygon `poly` (pixels, even-odd rule)
/// and in `clip`.
pub fn inside_polygon(poly: &[(i32, i32)], step: i32, clip: &Rect) -> Vec<(i32, i32)> {
    if poly.len() < 3 {
        return Vec::new();
    }
    let x0 = poly.iter().map(|p| p.0).min().unwrap_or(0).max(clip.x0);
    let x1 = poly.iter().map(|p| p.0).max().unwrap_or(0).min(clip.x1 - 1);
    let y0 = poly.iter().map(|p| p.1).min().unwrap_or(0).max(clip.y0);
    let y1 = poly.iter().map(|p| p.1).max().unwrap_or(0).min(clip.y1 - 1);
    let step = step.max(1) as usize;
    let mut out = Vec::new();
    for y in (y0..=y1).step_by(step) {
        for x in (x0..=x1).step_by(step) {
            let mut inside = false;
            let mut j = poly.len() - 1;
            for i in 0..poly.len() {
                let (pi, pj) = (poly[i], poly[j]);
                if (pi.1 > y) != (pj.1 > y) {
                    let cross = f64::from(pj.0 - pi.0) * f64::from(y - pi.1)
                        / f64::from(pj.1 - pi.1)
                        + f64::from(pi.0);
                    if f64::from(x) < cross {
                        inside = !inside;
                    }
                }
                j = i;
            }
            if inside {
                out.push((x, y));
            }
        }
    }
    out
}

/// Tick values for the range (lo, hi): multiples of 1, 2, 2.5 or 5 × 10ᵏ, at most `max`
/// of them (at least 2 for a finite range of positive width).
pub fn nice_ticks(lo: f64, hi: f64, max: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return Vec::new();
    }
    let max = max.max(2);
    let span = hi - lo;
    let raw = span / (max - 1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let mut ticks = Vec::new();
    for m in [1.0, 2.0, 2.5, 5.0, 10.0, 20.0] {
        let step = m * mag;
        let first = (lo / step).ceil();
        // n·m/10ᵏ rather than n·(m·10⁻ᵏ): 3 × 0.2 is 0.6000000000000001, 6/10 is 0.6
        let at = |n: f64| {
            if mag < 1.0 {
                n * m / (1.0 / mag).round()
            } else {
                n * m * mag
            }
        };
        ticks = (0..=max)
            .map(|k| at(first + k as f64))
            .take_while(|v| *v <= hi + 1e-9 * span)
            .map(|v| if v.abs() < 1e-9 * step { 0.0 } else { v })
            .collect();
        if ticks.len() <= max {
            break;
        }
    }
    ticks
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_title_is_wrapped_then_shrunk_into_its_width() {
        let t = "mean settling time [s], of the seeds that settled, over 10 seeds, scenario \"paper-default\", seeds from 1";
        let b = fit_text(t, 500, 8, 976, 20.0);
        let area = Rect::new(12, 0, 988, 760);
        assert!(b.lines.iter().all(|l| l.rect.within(&area)), "{b:?}");
        // nothing is lost: the lines joined are the text
        let joined: Vec<&str> = b.lines.iter().map(|l| l.text.as_str()).collect();
        assert_eq!(joined.join(" "), t);
        // a short one stays on one line at its size
        let s = fit_text("Residual histogram", 500, 8, 976, 20.0);
        assert_eq!((s.lines.len(), s.size), (1, 20.0));
        // a text without spaces, far too wide, is cut at characters and still fits
        let long = "x".repeat(400);
        let c = fit_text(&long, 200, 0, 380, 22.0);
        assert!(c.lines.iter().all(|l| l.rect.width() <= 380));
        assert_eq!(c.lines.iter().map(|l| l.text.len()).sum::<usize>(), 400);
    }

    #[test]
    fn the_emptiest_corner_is_the_one_without_data() {
        let plot = Rect::new(100, 50, 900, 450);
        // data along the top and the left: only the lower right is free
        let mut pts: Vec<(i32, i32)> = (100..900).step_by(4).map(|x| (x, 60)).collect();
        pts.extend((50..450).step_by(4).map(|y| (110, y)));
        pts.extend((100..500).step_by(4).map(|x| (x, 440)));
        let (c, r, n) = emptiest_corner(plot, (200, 100), &pts, Corner::UpperRight).unwrap();
        assert_eq!((c, n), (Corner::LowerRight, 0));
        assert_eq!(count_inside(&r, &pts), 0);
        assert!(r.within(&plot));
        // a tie keeps the preferred place
        let (c, _, _) = emptiest_corner(plot, (100, 50), &[], Corner::LowerLeft).unwrap();
        assert_eq!(c, Corner::LowerLeft);
        // a box larger than the area has no place inside
        assert!(emptiest_corner(plot, (900, 10), &[], Corner::UpperLeft).is_none());
    }

    #[test]
    fn pixels_along_a_line_and_inside_a_polygon() {
        let clip = Rect::new(0, 0, 100, 100);
        let p = along(&[(0, 0), (99, 0)], 3.0, &clip);
        assert!(p.len() >= 33 && p.iter().all(|q| q.1 == 0));
        assert!(along(&[(-50, -5), (500, -5)], 3.0, &clip).is_empty());
        let tri = inside_polygon(&[(0, 0), (90, 0), (0, 90)], 10, &clip);
        assert!(tri.contains(&(10, 10)) && !tri.contains(&(80, 80)));
    }

    #[test]
    fn nice_ticks_are_round_and_inside() {
        assert_eq!(nice_ticks(0.0, 1.0, 6), vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0]);
        let t = nice_ticks(0.213, 0.934, 8);
        assert!(t.len() >= 2 && t.len() <= 8, "{t:?}");
        assert!(t.iter().all(|v| (0.213..=0.934).contains(v)));
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
        assert_eq!(map_axis(0.0, (0.0, 1.0), (10, 110)), 10);
        assert_eq!(map_axis(1.0, (0.0, 1.0), (110, 10)), 10);
    }
}
