//! The arguments of the library's calls that the skins expose (a flag of the CLI, a keyword of
//! Python), and the messages that name them.
//!
//! A message about an argument is kept in pieces ([`Message`]): text, an argument, an argument
//! with its value. Each skin spells the arguments its own way when it renders one, through an
//! exhaustive `match` over [`Arg`] that the compiler checks: the CLI as its flags
//! (`--window 0.01 s …; use --window >= 0.05 s`), Python as its keywords (`window = 0.01 s …;
//! use window >= 0.05 s`). The library's own rendering ([`fmt::Display`], also what artifacts
//! such as `identify.json` record) names the library's arguments, so no text of the library
//! spells a flag of one skin.
//!
//! ```
//! use smcbench_analysis::arg::{Arg, Message};
//! let m = smcbench_analysis::message![(Arg::Fix, "mass"), ": not a parameter; see ", Arg::Window];
//! assert_eq!(m.to_string(), "fix = mass: not a parameter; see window");
//! let cli = m.render(|a, v| match v {
//!     Some(v) => format!("--{} {v}", a.name().replace('_', "-")),
//!     None => format!("--{}", a.name().replace('_', "-")),
//! });
//! assert_eq!(cli, "--fix mass: not a parameter; see --window");
//! ```

use std::fmt;

use crate::fmt::Esc;

/// An argument of a library call that a skin exposes as an option.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Arg {
    /// The controllers a comparison runs.
    Controllers,
    /// The output directory or file.
    Out,
    /// Finish a sweep that an earlier run in the same directory started.
    Resume,
    /// One part of a sweep split over machines, `I/N`.
    Shard,
    /// A swept scenario key and its values.
    Param,
    /// The number of seeds per cell of a sweep.
    Seeds,
    /// The first seed.
    Seed,
    /// The columns of a log that hold time, position and control.
    Columns,
    /// The factors that bring a log's columns to SI units.
    Scale,
    /// Parameters an identification holds at the scenario's values.
    Fix,
    /// The length of the first identification pass's windows.
    Window,
    /// The length of the second identification pass's windows.
    RefineWindow,
    /// The largest measurement delay an identification searches.
    DelaySearch,
    /// The grid of cogging periods an identification searches.
    CoggingPeriodSearch,
    /// Write an identified scenario whose parameters the data do not determine.
    AllowUndetermined,
    /// Write the feed-forward that cancels the identified gravity residual.
    RetuneFeedforward,
}

impl Arg {
    /// Every argument, in declaration order.
    pub const ALL: [Arg; 16] = [
        Arg::Controllers,
        Arg::Out,
        Arg::Resume,
        Arg::Shard,
        Arg::Param,
        Arg::Seeds,
        Arg::Seed,
        Arg::Columns,
        Arg::Scale,
        Arg::Fix,
        Arg::Window,
        Arg::RefineWindow,
        Arg::DelaySearch,
        Arg::CoggingPeriodSearch,
        Arg::AllowUndetermined,
        Arg::RetuneFeedforward,
    ];

    /// The library's name of the argument (`refine_window`): a field of an options struct.
    pub const fn name(self) -> &'static str {
        match self {
            Arg::Controllers => "controllers",
            Arg::Out => "out",
            Arg::Resume => "resume",
            Arg::Shard => "shard",
            Arg::Param => "param",
            Arg::Seeds => "seeds",
            Arg::Seed => "seed",
            Arg::Columns => "columns",
            Arg::Scale => "scale",
            Arg::Fix => "fix",
            Arg::Window => "window",
            Arg::RefineWindow => "refine_window",
            Arg::DelaySearch => "delay_search",
            Arg::CoggingPeriodSearch => "cogging_period_search",
            Arg::AllowUndetermined => "allow_undetermined",
            Arg::RetuneFeedforward => "retune_feedforward",
        }
    }
}

/// A piece of a [`Message`].
#[derive(Clone, Debug, PartialEq)]
pub enum Piece {
    /// Text, shown as it is (hidden characters escaped).
    Text(String),
    /// An argument, named.
    Arg(Arg),
    /// An argument with the value it was given.
    Value(Arg, String),
}

impl From<&str> for Piece {
    fn from(s: &str) -> Self {
        Piece::Text(s.into())
    }
}

impl From<String> for Piece {
    fn from(s: String) -> Self {
        Piece::Text(s)
    }
}

impl From<Arg> for Piece {
    fn from(a: Arg) -> Self {
        Piece::Arg(a)
    }
}

impl<T: fmt::Display> From<(Arg, T)> for Piece {
    fn from((a, v): (Arg, T)) -> Self {
        Piece::Value(a, v.to_string())
    }
}

/// A message that names arguments: each skin renders it with its own spelling of them
/// ([`Message::render`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Message(Vec<Piece>);

/// A [`Message`] from pieces: text (`&str`, `String`), an [`Arg`], or `(Arg, value)`.
#[macro_export]
macro_rules! message {
    ($($piece:expr),+ $(,)?) => {
        $crate::arg::Message::from_pieces([$($crate::arg::Piece::from($piece)),+])
    };
}

impl Message {
    /// The message of `pieces`, in order.
    pub fn from_pieces(pieces: impl IntoIterator<Item = Piece>) -> Self {
        Self(pieces.into_iter().collect())
    }

    /// Its pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.0
    }

    /// The arguments it names, in order (with repeats).
    pub fn args(&self) -> impl Iterator<Item = Arg> + '_ {
        self.0.iter().filter_map(|p| match p {
            Piece::Arg(a) | Piece::Value(a, _) => Some(*a),
            Piece::Text(_) => None,
        })
    }

    /// The message with each argument spelled by `spell(arg, value)` (the value when the
    /// piece has one); text and values have their hidden characters escaped.
    pub fn render(&self, mut spell: impl FnMut(Arg, Option<&str>) -> String) -> String {
        let mut s = String::new();
        for p in &self.0 {
            match p {
                Piece::Text(t) => s.push_str(&Esc(t).to_string()),
                Piece::Arg(a) => s.push_str(&spell(*a, None)),
                Piece::Value(a, v) => s.push_str(&spell(*a, Some(&Esc(v).to_string()))),
            }
        }
        s
    }
}

/// The library's rendering: `name` for an argument, `name = value` with its value.
impl fmt::Display for Message {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.render(|a, v| match v {
            Some(v) => format!("{} = {v}", a.name()),
            None => a.name().to_string(),
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_distinct_snake_case_and_all_is_every_variant() {
        let mut names: Vec<&str> = Arg::ALL.iter().map(|a| a.name()).collect();
        assert!(names
            .iter()
            .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '_')));
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), Arg::ALL.len());
        // ALL holds every variant: a match without a wildcard fails to compile when one is
        // added, and its index is the variant's place in ALL
        for (i, a) in Arg::ALL.iter().enumerate() {
            let at = match a {
                Arg::Controllers => 0,
                Arg::Out => 1,
                Arg::Resume => 2,
                Arg::Shard => 3,
                Arg::Param => 4,
                Arg::Seeds => 5,
                Arg::Seed => 6,
                Arg::Columns => 7,
                Arg::Scale => 8,
                Arg::Fix => 9,
                Arg::Window => 10,
                Arg::RefineWindow => 11,
                Arg::DelaySearch => 12,
                Arg::CoggingPeriodSearch => 13,
                Arg::AllowUndetermined => 14,
                Arg::RetuneFeedforward => 15,
            };
            assert_eq!(at, i, "{a:?}");
        }
    }

    #[test]
    fn a_message_renders_its_pieces_in_order_and_escapes_text_and_values() {
        let m = message![
            (Arg::Out, "a\u{1b}b"),
            ": in use\r; choose another ",
            Arg::Out
        ];
        assert_eq!(
            m.to_string(),
            "out = a\\u{1b}b: in use\\r; choose another out"
        );
        assert_eq!(m.args().collect::<Vec<_>>(), [Arg::Out, Arg::Out]);
        let shout = m.render(|a, v| format!("<{}|{}>", a.name(), v.unwrap_or("-")));
        assert_eq!(shout, "<out|a\\u{1b}b>: in use\\r; choose another <out|->");
    }
}
