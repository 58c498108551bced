//! The one rule for user text (a scenario or controller name, a key, a log's column) that
//! reaches markup: the SVG figures, `report.html` and the replay report.
//!
//! XML 1.0 forbids the C0 controls other than tab, newline and carriage return even as
//! character references (`&#27;` is as ill-formed as a raw ESC), and discourages DEL and the
//! C1 controls. So before text reaches markup, [`visible`] replaces them by visible
//! characters: a C0 control by its Unicode control picture (U+2400 + code: ESC → `␛`,
//! BEL → `␇`, NUL → `␀`, CR → `␍`), DEL by `␡` (U+2421), a C1 control (U+0080–U+009F) and
//! the non-characters U+FFFE, U+FFFF by the replacement character `�` (U+FFFD). Tab and
//! newline are kept (XML whitespace; a carriage return is replaced, as XML parsers would
//! turn it into a newline). Then [`esc`] escapes `&`, `<`, `>`
//! and `"` for HTML text and attributes; the SVG backend (plotters) escapes those itself, and
//! every figure is drawn through [`VisibleText`], which applies [`visible`] to every text it
//! draws or measures.

use std::borrow::Cow;

use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
};

/// The visible stand-in of `c` in markup, or `None` when `c` is written as is (see the
/// module).
pub fn replacement(c: char) -> Option<char> {
    match c {
        '\t' | '\n' => None,
        '\u{0}'..='\u{1f}' => char::from_u32(0x2400 + c as u32),
        '\u{7f}' => Some('\u{2421}'),
        '\u{80}'..='\u{9f}' | '\u{fffe}' | '\u{ffff}' => Some('\u{fffd}'),
        _ => None,
    }
}

/// `s` with every character that markup must not carry replaced by its visible stand-in
/// ([`replacement`]); borrowed when there is none.
pub fn visible(s: &str) -> Cow<'_, str> {
    if !s.chars().any(|c| replacement(c).is_some()) {
        return Cow::Borrowed(s);
    }
    Cow::Owned(s.chars().map(|c| replacement(c).unwrap_or(c)).collect())
}

/// HTML-escapes text for an element's content or a double-quoted attribute: the
/// [`visible`] stand-ins, then `&`, `<`, `>` and `"`.
pub fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            c => out.push(replacement(c).unwrap_or(c)),
        }
    }
    out
}

/// A backend whose every text (titles, labels, legends, ticks) is [`visible`] before it is
/// drawn or measured; everything else goes to the wrapped backend.
pub struct VisibleText<B>(pub B);

impl<B: DrawingBackend> DrawingBackend for VisibleText<B> {
    type ErrorType = B::ErrorType;

    delegate_backend!();

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_text(&visible(text), style, pos)
    }
    fn estimate_text_size<S: BackendTextStyle>(
        &self,
        text: &str,
        style: &S,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        self.0.estimate_text_size(&visible(text), style)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_control_has_a_visible_stand_in_and_nothing_else_changes() {
        for c in (0u32..=0x10ffff).filter_map(char::from_u32) {
            let r = replacement(c);
            let xml_forbidden =
                matches!(c, '\u{0}'..='\u{8}' | '\u{b}'..='\u{1f}' | '\u{fffe}' | '\u{ffff}');
            if xml_forbidden || c == '\u{7f}' || ('\u{80}'..='\u{9f}').contains(&c) {
                let r = r.unwrap_or_else(|| panic!("{c:?} has no stand-in"));
                assert!(
                    !r.is_control() && replacement(r).is_none(),
                    "{c:?} -> {r:?}"
                );
            } else {
                assert_eq!(r, None, "{c:?}");
            }
        }
        assert_eq!(visible("x\u{1b}[31mRED\u{7}"), "x␛[31mRED␇");
        assert_eq!(visible("\u{7f}\u{85}\u{ffff}"), "␡��");
        assert!(matches!(visible("plain <&> \t\n"), Cow::Borrowed(_)));
    }

    #[test]
    fn esc_escapes_markup_and_controls() {
        assert_eq!(esc("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
        assert_eq!(
            esc("<!--<script>]]>\u{1b}\u{0}"),
            "&lt;!--&lt;script&gt;]]&gt;␛␀"
        );
    }
}
