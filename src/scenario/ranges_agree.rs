//! Tests that every way of giving `[agents]` settings meets the one range of `AGENT_KEYS`:
//! a scenario file (`Scenario::from_toml`), the command line's `--set KEY=VALUE`
//! (`agents::with_overrides`) and settings built in code (`AgentSettings::validate`, what
//! `train` and `reproduce` call). The probe values are derived from each key's `Range`, so a
//! key added to the table is probed without a line here.

use toml::Value;

use super::agent_keys::{AGENT_KEYS, AGENT_RULES};
use super::agents::{overlay, with_overrides, AgentSettings};
use super::keys::{key, Bound, End, Key, Kind, Range};
use super::schema::Scenario;

/// The settings every probe starts from: the paper's, but the smallest batch, so that the
/// buffer can go down to its lowest capacity without the batch rule refusing it.
fn base() -> AgentSettings {
    AgentSettings {
        batch_size: 1,
        ..AgentSettings::default()
    }
}

/// `base()` as the scenario document the derived ends read (`agents.replay_capacity`).
fn base_root() -> Value {
    let agents = Value::Table(overlay(base(), &toml::Table::new()));
    Value::Table(toml::Table::from_iter([("agents".to_string(), agents)]))
}

/// A value as a file writes it: an integer key's as an integer, a list key's as a list.
fn written(kind: &Kind, x: f64) -> String {
    match kind {
        Kind::Int(_) => format!("{}", x as i64),
        Kind::Ints(_) => format!("[{}]", x as i64),
        _ => format!("{x:?}"),
    }
}

/// One probe of an end: the value, and whether the range holds it.
struct Probe {
    value: f64,
    inside: bool,
}

/// The probes of one end of a range: just outside it (the end itself when open, the next
/// number beyond it when closed), and just inside it (the end itself when closed, the next
/// number within it when open). "Next" is the next integer for integer keys, the next
/// float otherwise.
fn probes(b: &Bound, lower: bool, integer: bool, root: &Value) -> [Probe; 2] {
    let v = b
        .end
        .value(root)
        .expect("the base settings hold every key an end reads");
    let (out, inward) = match (integer, lower) {
        (true, true) => (v - 1.0, v + 1.0),
        (true, false) => (v + 1.0, v - 1.0),
        (false, true) => (v.next_down(), v.next_up()),
        (false, false) => (v.next_up(), v.next_down()),
    };
    let (outside, inside) = if b.closed { (out, v) } else { (v, inward) };
    [
        Probe {
            value: outside,
            inside: false,
        },
        Probe {
            value: inside,
            inside: true,
        },
    ]
}

/// Every probe of key `k` (none for a key without a range: a flag, a choice, a text).
fn key_probes(k: &Key, root: &Value) -> Vec<Probe> {
    let (r, integer): (Range, bool) = match k.kind {
        Kind::Real(r) => (r, false),
        Kind::Int(r) | Kind::Ints(r) => (r, true),
        Kind::Bool | Kind::Choice(_) | Kind::Text => return Vec::new(),
        _ => panic!(
            "{}: a kind of list no [agents] key had; probe it here",
            k.path
        ),
    };
    let ends = [(r.lo, true), (r.hi, false)];
    ends.iter()
        .filter_map(|(b, lower)| b.map(|b| probes(&b, *lower, integer, root)))
        .flatten()
        .collect()
}

/// The key's name within `[agents]`.
fn leaf(k: &Key) -> &'static str {
    k.path.strip_prefix("agents.").expect("an [agents] key")
}

/// `value` (as written) for key `k` through the three paths: a scenario file, `--set`, and
/// settings built in code then validated. Each gives the settings or the error's text.
fn three_paths(k: &Key, value: &str) -> [Result<AgentSettings, String>; 3] {
    let parsed: toml::Table = format!("{} = {value}", leaf(k)).parse().unwrap();
    let agents = Value::Table(overlay(base(), &parsed));
    let file = toml::to_string(&toml::Table::from_iter([(
        "agents".to_string(),
        agents.clone(),
    )]));
    let from_file = Scenario::from_toml(&file.unwrap()).map(|s| s.agents);
    let from_set = with_overrides(&base(), None, &[format!("{}={value}", leaf(k))]);
    let built: AgentSettings = agents.try_into().expect("a value of the key's type");
    let in_code = built.validate().map(|()| built);
    [from_file, from_set, in_code].map(|r| r.map_err(|e| e.to_string()))
}

/// The number settings `a` hold at key `k` (a list key's first item).
fn held(a: &AgentSettings, k: &Key) -> f64 {
    let v = &overlay(a.clone(), &toml::Table::new())[leaf(k)];
    let v = v.as_array().map_or(v, |l| &l[0]);
    v.as_float().or(v.as_integer().map(|i| i as f64)).unwrap()
}

#[test]
fn every_agent_range_is_the_same_for_a_file_set_and_code() {
    let root = base_root();
    for k in AGENT_KEYS {
        let probes = key_probes(k, &root);
        let ranged = !matches!(k.kind, Kind::Bool | Kind::Choice(_) | Kind::Text);
        assert!(!ranged || probes.len() >= 2, "{}: no end to probe", k.path);
        for p in probes {
            let text = written(&k.kind, p.value);
            let [file, set, code] = three_paths(k, &text);
            let case = format!("{} = {text}", k.path);
            if p.inside {
                for got in [file, set, code] {
                    let a = got.unwrap_or_else(|e| panic!("{case} refused: {e}"));
                    assert_eq!(held(&a, k), p.value, "{case}");
                }
            } else {
                let e = file.expect_err(&case);
                assert_eq!(
                    set.expect_err(&case),
                    e,
                    "{case}: --set and the file differ"
                );
                assert_eq!(
                    code.expect_err(&case),
                    e,
                    "{case}: code and the file differ"
                );
                let valid = format!("; valid: {}", k.valid(Some(&root)));
                assert!(
                    e.contains(&format!("`{}`", k.path)) && e.ends_with(&valid),
                    "{e}"
                );
            }
        }
    }
}

#[test]
fn the_agent_ranges_are_the_documented_ones() {
    // Hand-written from docs/SCENARIO.md and docs/AGENTS.md, at the ends a looser check
    // ("> 0", "≥ 0", "≥ 1" without the buffer) would pass: learning_rate in (0, 1], the AE
    // thresholds in [0, 1], a batch at most the buffer, at least one validation iteration
    // and one gradient step; the same verdict from a file, --set and code.
    let cases = [
        ("learning_rate", "1.5", false),
        ("learning_rate", "1.0", true),
        ("ae_drop_threshold", "1.5", false),
        ("ae_upper_margin", "1.01", false),
        ("ae_upper_margin", "1.0", true),
        ("batch_size", "1001", false),
        ("batch_size", "1000", true),
        ("validation_iterations", "0", false),
        ("gradient_steps", "0", false),
    ];
    for (name, value, ok) in cases {
        let k = key(AGENT_KEYS, &format!("agents.{name}")).unwrap();
        let [file, set, code] = three_paths(k, value);
        for got in [file, set, code] {
            assert_eq!(got.is_ok(), ok, "{name} = {value}: {got:?}");
        }
    }
}

#[test]
fn every_agent_rule_is_a_derived_end_of_the_key_it_names() {
    // A rule of `AGENT_RULES` is documentation of a check made by the key's range; the row
    // must name a key whose range has an end derived from the other key the rule names.
    for r in AGENT_RULES {
        let k = key(AGENT_KEYS, r.field).unwrap_or_else(|| panic!("no key {}", r.field));
        let (Kind::Int(range) | Kind::Real(range)) = k.kind else {
            panic!("{}: not a number", r.field);
        };
        let derived = [range.lo, range.hi]
            .into_iter()
            .flatten()
            .find_map(|b| match b.end {
                End::Of(formula, _) => Some(formula),
                End::Num(_) => None,
            });
        let formula = derived.unwrap_or_else(|| panic!("{}: no derived end", r.field));
        assert!(
            r.rule.contains(formula) && r.rule.contains(r.field),
            "{}",
            r.rule
        );
    }
}
