//! The key engine: what a scenario key is (`Key`: path, unit, `Kind` with its `Range`, why,
//! meaning), how a value is checked against it (`check_all`), how `scenario show` comments
//! it (`annotate`) and how docs/SCENARIO.md lists it (`reference_markdown`). The tables
//! themselves are `model_keys::MODEL_KEYS` and `agent_keys::AGENT_KEYS`; this file knows no
//! key and imports nothing else of `scenario`, so every other file of it may use it.
//!
//! Keys are looked up by their dotted TOML path in the scenario serialised as a
//! `toml::Value`, so a table names exactly what a file writes. A path segment ending in `N`
//! (`candidates.uavN.x_m`) stands for that segment with any number (`candidates.uav2.x_m`).

use toml::Value;

use crate::error::{Error, Result};

/// One end of a numeric range.
#[derive(Debug, Clone, Copy)]
pub enum End {
    /// A fixed number.
    Num(f64),
    /// A value derived from other keys: the formula as the documentation writes it, and its
    /// value on a serialised scenario (None when the keys it reads are absent).
    Of(&'static str, fn(&Value) -> Option<f64>),
}

/// One end of a range and whether it belongs to it.
#[derive(Debug, Clone, Copy)]
pub struct Bound {
    pub end: End,
    pub closed: bool,
}

/// A range of numbers; a missing end is unbounded (beyond being finite).
#[derive(Debug, Clone, Copy)]
pub struct Range {
    pub lo: Option<Bound>,
    pub hi: Option<Bound>,
}

/// What a key holds.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// A finite float in the range.
    Real(Range),
    /// An integer in the range.
    Int(Range),
    /// Exactly `n` floats, each in the range.
    Fixed(usize, Range),
    /// At least one float, strictly ascending, each in the range.
    Ascending(Range),
    /// At least one integer, each in the range.
    Ints(Range),
    /// At least one point [x, y], each coordinate in the range, no point twice.
    Points(Range),
    Bool,
    /// One of these strings.
    Choice(&'static [&'static str]),
    /// Any text.
    Text,
}

/// One key of a scenario file.
#[derive(Debug, Clone, Copy)]
pub struct Key {
    /// Dotted TOML path, e.g. `layout.carrier_ghz`.
    pub path: &'static str,
    /// Unit ("" for a number without one).
    pub unit: &'static str,
    pub kind: Kind,
    /// Why the range is what it is (short: it goes into `scenario show`'s comments and into
    /// the error message).
    pub why: &'static str,
    /// What the key means (docs/SCENARIO.md).
    pub meaning: &'static str,
}

/// A rule between keys, as the docs and the error give it; `field` is the key its error
/// names. The check itself is code (`validate.rs`) or a derived end of a range (`End::Of`).
#[derive(Debug, Clone, Copy)]
pub struct Rule {
    pub field: &'static str,
    pub rule: &'static str,
}

/// `[lo, hi]`.
pub const fn closed(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: true,
        }),
    }
}

/// `(lo, hi]`.
pub const fn open_closed(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: false,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: true,
        }),
    }
}

/// `[lo, hi)`.
pub const fn closed_open(lo: f64, hi: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: Some(Bound {
            end: End::Num(hi),
            closed: false,
        }),
    }
}

/// `≥ lo`.
pub const fn at_least(lo: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: true,
        }),
        hi: None,
    }
}

/// `> lo`.
pub const fn above(lo: f64) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: false,
        }),
        hi: None,
    }
}

/// `[lo, derived]` or `[lo, derived)`.
pub const fn up_to(lo: f64, lo_closed: bool, hi: End, hi_closed: bool) -> Range {
    Range {
        lo: Some(Bound {
            end: End::Num(lo),
            closed: lo_closed,
        }),
        hi: Some(Bound {
            end: hi,
            closed: hi_closed,
        }),
    }
}

/// The value at a dotted path.
pub fn lookup<'a>(root: &'a Value, path: &str) -> Option<&'a Value> {
    path.split('.').try_fold(root, |v, k| v.get(k))
}

/// The number at a dotted path (integers as f64).
pub fn number(root: &Value, path: &str) -> Option<f64> {
    as_num(lookup(root, path)?)
}

impl End {
    /// The number, on the scenario `root` for a derived end.
    pub fn value(&self, root: &Value) -> Option<f64> {
        match self {
            End::Num(x) => Some(*x),
            End::Of(_, f) => f(root),
        }
    }

    /// As text: the number, or the formula with its value on `root` when there is one.
    fn text(&self, root: Option<&Value>) -> String {
        match self {
            End::Num(x) => fmt_num(*x),
            End::Of(formula, f) => match root.and_then(f) {
                Some(v) => format!("{formula} = {}", fmt_num(v)),
                None => formula.to_string(),
            },
        }
    }
}

/// A number as short as it reads well: integers without a fraction (from 10⁵ on as `2e9`),
/// others to 4 decimals at most.
pub fn fmt_num(x: f64) -> String {
    if x == x.trunc() && x.abs() >= 1e5 {
        format!("{x:e}")
    } else if x == x.trunc() {
        format!("{x}")
    } else if x.abs() >= 1e-3 {
        let s = format!("{x:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:e}")
    }
}

impl Range {
    /// Whether `x` lies in the range (None: a derived end could not be evaluated, which
    /// only happens on a document that lacks the keys it reads; then that end is skipped).
    pub fn contains(&self, x: f64, root: &Value) -> bool {
        if !x.is_finite() {
            return false;
        }
        let lo_ok = self.lo.is_none_or(|b| match b.end.value(root) {
            Some(v) if b.closed => x >= v,
            Some(v) => x > v,
            None => true,
        });
        let hi_ok = self.hi.is_none_or(|b| match b.end.value(root) {
            Some(v) if b.closed => x <= v,
            Some(v) => x < v,
            None => true,
        });
        lo_ok && hi_ok
    }

    /// As text: `[0.5, 100]`, `(0, 1]`, `≥ 1`, `> 0`; derived ends with their value on
    /// `root` when given.
    pub fn text(&self, root: Option<&Value>) -> String {
        match (self.lo, self.hi) {
            (Some(lo), Some(hi)) => format!(
                "{}{}, {}{}",
                if lo.closed { "[" } else { "(" },
                lo.end.text(root),
                hi.end.text(root),
                if hi.closed { "]" } else { ")" }
            ),
            (Some(lo), None) => format!(
                "{} {}",
                if lo.closed { "≥" } else { ">" },
                lo.end.text(root)
            ),
            (None, Some(hi)) => format!(
                "{} {}",
                if hi.closed { "≤" } else { "<" },
                hi.end.text(root)
            ),
            (None, None) => "finite".to_string(),
        }
    }
}

impl Kind {
    /// The valid values as text (without the unit).
    pub fn text(&self, root: Option<&Value>) -> String {
        match self {
            Kind::Real(r) => r.text(root),
            Kind::Int(r) => format!("integer {}", r.text(root)),
            Kind::Fixed(n, r) => format!("exactly {n} values, each {}", r.text(root)),
            Kind::Ascending(r) => format!("≥ 1 values, ascending, each {}", r.text(root)),
            Kind::Ints(r) => format!("≥ 1 integers, each {}", r.text(root)),
            Kind::Points(r) => format!(
                "≥ 1 points [x, y] without repeats, each coordinate {}",
                r.text(root)
            ),
            Kind::Bool => "true or false".to_string(),
            Kind::Choice(c) => c
                .iter()
                .map(|s| format!("\"{s}\""))
                .collect::<Vec<_>>()
                .join(" or "),
            Kind::Text => "any text".to_string(),
        }
    }
}

impl Key {
    /// The valid values with the unit and the reason, as an error message or a comment
    /// gives them, derived ends evaluated on `root`.
    pub fn valid(&self, root: Option<&Value>) -> String {
        let mut s = self.kind.text(root);
        if !self.unit.is_empty() {
            s = format!("{s} {}", self.unit);
        }
        if !self.why.is_empty() {
            s = format!("{s} ({})", self.why);
        }
        s
    }

    fn refuse(&self, got: String, root: &Value) -> Error {
        Error::Field {
            field: self.path.to_string(),
            problem: format!("{got}; valid: {}", self.valid(Some(root))),
        }
    }

    fn check_number(&self, x: f64, r: &Range, what: &str, root: &Value) -> Result<()> {
        if r.contains(x, root) {
            Ok(())
        } else if x.is_finite() {
            Err(self.refuse(format!("{what}{x} is out of range"), root))
        } else {
            Err(self.refuse(format!("{what}{x} is not a finite number"), root))
        }
    }

    /// Checks the value `v` of this key, other keys' values read from `root`.
    pub fn check(&self, v: &Value, root: &Value) -> Result<()> {
        match self.kind {
            Kind::Real(r) | Kind::Int(r) => match as_num(v) {
                Some(x) => self.check_number(x, &r, "", root),
                None => Err(self.refuse(format!("got {v}"), root)),
            },
            Kind::Fixed(n, r) => {
                let xs = self.items(v, root)?;
                if xs.len() != n {
                    return Err(self.refuse(format!("got {} values", xs.len()), root));
                }
                self.check_items(&xs, &r, false, root)
            }
            Kind::Ascending(r) | Kind::Ints(r) => {
                let xs = self.items(v, root)?;
                if xs.is_empty() {
                    return Err(self.refuse("got an empty list".to_string(), root));
                }
                self.check_items(&xs, &r, matches!(self.kind, Kind::Ascending(_)), root)
            }
            Kind::Points(r) => self.check_points(v, &r, root),
            Kind::Bool | Kind::Choice(_) | Kind::Text => Ok(()),
        }
    }

    /// A list of [x, y] points: each a pair in the range, none repeated.
    fn check_points(&self, v: &Value, r: &Range, root: &Value) -> Result<()> {
        let Some(a) = v.as_array().filter(|a| !a.is_empty()) else {
            return Err(self.refuse(format!("got {v}"), root));
        };
        let mut seen: Vec<[f64; 2]> = Vec::with_capacity(a.len());
        for (i, p) in a.iter().enumerate() {
            let xy = self.items(p, root)?;
            let &[x, y] = xy.as_slice() else {
                let got = format!("point {} has {} values, not 2", i + 1, xy.len());
                return Err(self.refuse(got, root));
            };
            self.check_items(&xy, r, false, root)?;
            if let Some(j) = seen.iter().position(|q| *q == [x, y]) {
                let got = format!("point {} repeats point {}", i + 1, j + 1);
                return Err(self.refuse(got, root));
            }
            seen.push([x, y]);
        }
        Ok(())
    }

    /// The numbers of a list value.
    fn items(&self, v: &Value, root: &Value) -> Result<Vec<f64>> {
        let Some(a) = v.as_array() else {
            return Err(self.refuse(format!("got {v}"), root));
        };
        a.iter()
            .enumerate()
            .map(|(i, x)| {
                as_num(x).ok_or_else(|| self.refuse(format!("item {} is {x}", i + 1), root))
            })
            .collect()
    }

    fn check_items(&self, xs: &[f64], r: &Range, ascending: bool, root: &Value) -> Result<()> {
        for (i, x) in xs.iter().enumerate() {
            self.check_number(*x, r, &format!("item {} = ", i + 1), root)?;
            if ascending && i > 0 && *x <= xs[i - 1] {
                let got = format!("item {} = {x} is not above the one before", i + 1);
                return Err(self.refuse(got, root));
            }
        }
        Ok(())
    }
}

/// A TOML number as f64 (integers too).
fn as_num(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// Checks every key of `keys` that `root` holds.
pub fn check_all(keys: &[Key], root: &Value) -> Result<()> {
    for k in keys {
        if let Some(v) = lookup(root, k.path) {
            k.check(v, root)?;
        }
    }
    Ok(())
}

/// Whether the file path `path` is the table path `pattern`: segment by segment equal, but
/// that a pattern segment ending in `N` (not the last) matches its stem followed by digits.
fn matches(pattern: &str, path: &str) -> bool {
    let want: Vec<&str> = pattern.split('.').collect();
    let got: Vec<&str> = path.split('.').collect();
    let numbered = |w: &str, g: &str| {
        let digits = w.strip_suffix('N').and_then(|stem| g.strip_prefix(stem));
        digits.is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
    };
    want.len() == got.len()
        && (want.iter().zip(&got).enumerate())
            .all(|(i, (w, g))| w == g || (i + 1 < want.len() && numbered(w, g)))
}

/// The key at `path` in `keys` (`candidates.uav2.x_m` is `candidates.uavN.x_m`).
pub fn key<'a>(keys: &'a [Key], path: &str) -> Option<&'a Key> {
    keys.iter().find(|k| matches(k.path, path))
}

/// The rule of `rules` whose error names `field` ("" when there is none).
pub fn rule(rules: &[Rule], field: &str) -> &'static str {
    rules
        .iter()
        .find(|r| r.field == field)
        .map_or("", |r| r.rule)
}

/// `text` (a TOML document from `toml::to_string`) with a comment after every key `keys`
/// describes: its unit, valid values (derived ends evaluated on `root`) and why. A line
/// inside a multi-line string is never touched, so the text still parses to the same
/// document.
pub fn annotate(text: &str, keys: &[Key], root: &Value) -> String {
    let mut out = String::with_capacity(text.len() * 2);
    let mut table = String::new();
    let mut in_multiline = false;
    for line in text.lines() {
        out.push_str(line);
        let quotes = line.matches("\"\"\"").count() + line.matches("'''").count();
        if in_multiline {
            in_multiline = quotes % 2 == 0;
        } else if let Some(h) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = h.trim().to_string();
        } else if let Some((k, _)) = line.split_once(" = ") {
            in_multiline = quotes % 2 == 1;
            let path = if table.is_empty() {
                k.trim().to_string()
            } else {
                format!("{table}.{}", k.trim())
            };
            if let Some(key) = key(keys, &path).filter(|_| !in_multiline) {
                out.push_str("  # ");
                out.push_str(&key.valid(Some(root)));
            }
        }
        out.push('\n');
    }
    out
}

/// Markdown cell text: pipes escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The generated part of docs/SCENARIO.md: one table per section (key, unit, default,
/// valid values, why, meaning), defaults and derived ends taken from `defaults`, then the
/// rules between keys.
pub fn reference_markdown(keys: &[Key], rules: &[Rule], defaults: &Value) -> String {
    let mut out = String::new();
    let mut section: Option<String> = None;
    for k in keys {
        let sec = match k.path.rsplit_once('.') {
            Some((s, _)) => s.split('.').next().unwrap_or(s).to_string(),
            None => String::new(),
        };
        if section.as_deref() != Some(&sec) {
            let title = if sec.is_empty() {
                "top level".to_string()
            } else {
                format!("`[{sec}]`")
            };
            out.push_str(&format!(
                "\n### {title}\n\n| key | unit | default | valid | why | meaning |\n|---|---|---|---|---|---|\n"
            ));
            section = Some(sec);
        }
        let default = lookup(defaults, k.path).map_or(String::new(), |v| format!("`{v}`"));
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} |\n",
            k.path,
            if k.unit.is_empty() { "–" } else { k.unit },
            cell(&default),
            cell(&k.kind.text(Some(defaults))),
            cell(k.why),
            cell(k.meaning)
        ));
    }
    out.push_str("\n### Rules between keys\n\n| error names | rule |\n|---|---|\n");
    for r in rules {
        out.push_str(&format!("| `{}` | {} |\n", r.field, cell(r.rule)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_ending_in_n_stands_for_any_number() {
        let table = [Key {
            path: "a.itemN.x",
            unit: "",
            kind: Kind::Bool,
            why: "",
            meaning: "",
        }];
        for (path, found) in [
            ("a.itemN.x", true),
            ("a.item1.x", true),
            ("a.item12.x", true),
            ("a.item.x", false),
            ("a.item1b.x", false),
            ("a.item1", false),
            ("a.item1.x.y", false),
            ("b.item1.x", false),
        ] {
            assert_eq!(key(&table, path).is_some(), found, "{path}");
        }
        // The last segment is a key's own name, never a number pattern.
        let leaf = [Key {
            path: "a.itemN",
            ..table[0]
        }];
        assert!(key(&leaf, "a.item1").is_none());
    }
}
