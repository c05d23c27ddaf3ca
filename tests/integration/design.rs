//! docs/DESIGN.md held against the tree: the module map is generated from each file's own
//! first doc sentence, every file the "where a change goes" table names exists, and the
//! import structure read from the code (its `use` lines and `crate::` paths) has no circle
//! between files and no arrow back up the layers but the documented ones.
//!
//! `UPDATE_DESIGN_DOC=1` rewrites the generated parts of DESIGN.md instead of comparing;
//! `SKYHAUL_SHOW_IMPORTS=1 cargo test --release --locked --test integration design -- --nocapture`
//! prints every file → file arrow.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Arrows between rooms that run back up the layers, each with its reason in DESIGN.md.
const BACK_UP: &[(&str, &str)] = &[("scenario", "layout")];

/// The folders whose files the module map lists, with the comment marker of their doc.
const MAPPED: &[(&str, &str, &str)] = &[
    ("src", "rs", "//!"),
    ("python/src", "rs", "//!"),
    ("shaders", "wgsl", "//"),
    ("tests/integration", "rs", "//!"),
    ("tests/gpu", "rs", "//!"),
    ("benches", "rs", "//!"),
];

fn design_path() -> PathBuf {
    Path::new(ROOT).join("docs/DESIGN.md")
}

/// DESIGN.md as it stands; the tests run in parallel and UPDATE_DESIGN_DOC=1 rewrites the
/// file, so every read and rewrite holds this lock.
static DOC: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn read_design() -> String {
    let _g = DOC.lock().unwrap_or_else(|e| e.into_inner());
    std::fs::read_to_string(design_path()).unwrap()
}

/// Every file under `dir` (relative to the repository) ending in `.ext`, sorted.
fn files(dir: &str, ext: &str) -> Vec<String> {
    fn walk(p: &Path, ext: &str, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(p).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                walk(&path, ext, out);
            } else if path.extension().is_some_and(|x| x == ext) {
                out.push(path);
            }
        }
    }
    let mut out = Vec::new();
    walk(&Path::new(ROOT).join(dir), ext, &mut out);
    let mut names: Vec<String> = out
        .iter()
        .map(|p| {
            p.strip_prefix(ROOT)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/")
        })
        .collect();
    names.sort();
    names
}

/// Words a full stop follows without ending the sentence ("paper sec. III").
const ABBREVIATIONS: &[&str] = &[
    "sec", "Sec", "Fig", "Figs", "eq", "eqs", "Eq", "e.g", "i.e", "cf", "vs", "al",
];

/// The first sentence of a file's leading doc comment: the comment lines before the first
/// blank comment line, joined, cut at the first full stop that a capital, a backtick or the
/// end follows ("Fig. 5", "e.g. the" and "SPEC.md 4" do not end it).
fn first_sentence(text: &str, marker: &str) -> Option<String> {
    let mut para = String::new();
    for line in text.lines() {
        let t = line.trim_start();
        let Some(rest) = t.strip_prefix(marker) else {
            if para.is_empty() && t.is_empty() {
                continue;
            }
            break;
        };
        // `//!` lines of a WGSL file never occur; `///` is an item's doc, not the file's.
        if marker == "//" && rest.starts_with('/') {
            break;
        }
        let rest = rest.trim();
        if rest.is_empty() || rest.starts_with('#') {
            if para.is_empty() {
                continue;
            }
            break;
        }
        if !para.is_empty() {
            para.push(' ');
        }
        para.push_str(rest);
    }
    if para.is_empty() {
        return None;
    }
    let b = para.as_bytes();
    for i in 0..b.len() {
        if b[i] == b'.'
            && (i + 1 == b.len() || b[i + 1] == b' ')
            && !ABBREVIATIONS.contains(&para[..i].rsplit([' ', '(']).next().unwrap_or(""))
        {
            let next = b.get(i + 2).copied();
            if next.is_none_or(|c| c.is_ascii_uppercase() || c == b'`' || c == b'[') {
                return Some(para[..=i].to_string());
            }
        }
    }
    Some(para)
}

/// The generated module map: a table of every mapped file and its first doc sentence.
fn module_map() -> Result<String, Vec<String>> {
    let mut out = String::from("| file | what it holds (its first doc sentence) |\n|---|---|\n");
    let mut missing = Vec::new();
    for (dir, ext, marker) in MAPPED {
        for f in files(dir, ext) {
            let text = std::fs::read_to_string(Path::new(ROOT).join(&f)).unwrap();
            match first_sentence(&text, marker) {
                Some(s) => out.push_str(&format!("| `{f}` | {} |\n", s.replace('|', "\\|"))),
                None => missing.push(f),
            }
        }
    }
    if missing.is_empty() {
        Ok(out)
    } else {
        Err(missing)
    }
}

/// Replaces (UPDATE_DESIGN_DOC=1) or checks the part of DESIGN.md between the markers `tag`.
fn generated_part(doc: &mut String, tag: &str, want: &str) -> bool {
    let begin = format!("<!-- generated by tests/integration/design.rs ({tag}): begin -->\n");
    let end = format!("<!-- generated by tests/integration/design.rs ({tag}): end -->");
    let (head, rest) = doc
        .split_once(&begin)
        .unwrap_or_else(|| panic!("docs/DESIGN.md lacks the marker {begin:?}"));
    let (have, tail) = rest
        .split_once(&end)
        .unwrap_or_else(|| panic!("docs/DESIGN.md lacks the marker {end:?}"));
    let same = have == want;
    *doc = format!("{head}{begin}{want}{end}{tail}");
    same
}

fn check_generated(tag: &str, want: &str) {
    let _g = DOC.lock().unwrap_or_else(|e| e.into_inner());
    let mut doc = std::fs::read_to_string(design_path()).unwrap();
    let same = generated_part(&mut doc, tag, want);
    if std::env::var_os("UPDATE_DESIGN_DOC").is_some() {
        std::fs::write(design_path(), doc).unwrap();
        return;
    }
    assert!(
        same,
        "docs/DESIGN.md's {tag} is not what the tree makes: rerun \
         `UPDATE_DESIGN_DOC=1 cargo test --release --locked --test integration design`"
    );
}

#[test]
fn module_map_is_generated_from_the_tree() {
    let map = module_map().unwrap_or_else(|missing| {
        panic!("files without a leading doc comment for the module map: {missing:?}")
    });
    check_generated("module map", &map);
}

#[test]
fn first_sentence_stops_at_a_full_stop_before_a_capital() {
    let text = "//! Figs. 8 and 9: bars (SPEC.md 8; paper sec. III), e.g. the\n//! mean. Then more.\n//!\n//! Not this.";
    assert_eq!(
        first_sentence(text, "//!").unwrap(),
        "Figs. 8 and 9: bars (SPEC.md 8; paper sec. III), e.g. the mean."
    );
    assert_eq!(
        first_sentence("// One line\n\nfn x", "//").unwrap(),
        "One line"
    );
    assert_eq!(first_sentence("use x;\n//! late", "//!"), None);
}

/// Every file a backticked name of the "where a change goes" table stands for must exist:
/// a name with a `/` from the repository root or from `src/`, a bare file name anywhere
/// in the tree (templates such as `agents/<method>.rs` are skipped).
#[test]
fn where_a_change_goes_names_existing_files() {
    let doc = read_design();
    let section = doc
        .split_once("## Where a change goes")
        .expect("the section")
        .1;
    let section = section.split("\n## ").next().unwrap();
    let mut all: Vec<String> = Vec::new();
    for (dir, ext) in [
        ("src", "rs"),
        ("shaders", "wgsl"),
        ("tests", "rs"),
        ("docs", "md"),
    ] {
        all.extend(files(dir, ext));
    }
    let mut names = 0;
    let mut missing = Vec::new();
    for (i, part) in section.split('`').enumerate() {
        let is_file = [".rs", ".wgsl", ".md", ".py"]
            .iter()
            .any(|e| part.ends_with(e));
        if i % 2 == 0 || !is_file || part.contains('<') || part.contains(' ') {
            continue;
        }
        names += 1;
        let found = if part.contains('/') {
            Path::new(ROOT).join(part).is_file() || Path::new(ROOT).join("src").join(part).is_file()
        } else {
            all.iter().any(|f| f.rsplit('/').next() == Some(part))
        };
        if !found {
            missing.push(part.to_string());
        }
    }
    assert!(names >= 20, "only {names} file names read from the table");
    assert!(
        missing.is_empty(),
        "the change table names files that do not exist: {missing:?}"
    );
}

// ---------------------------------------------------------------------------------------
// The import structure.

/// The modules of the crate under `dir` (`src` or `python/src`), by module path.
fn modules(dir: &str) -> BTreeMap<Vec<String>, String> {
    let mut out = BTreeMap::new();
    for f in files(dir, "rs") {
        let rel = f.strip_prefix(&format!("{dir}/")).unwrap();
        let mut segs: Vec<String> = rel
            .trim_end_matches(".rs")
            .split('/')
            .map(String::from)
            .collect();
        if matches!(
            segs.last().map(String::as_str),
            Some("mod" | "lib" | "main")
        ) {
            segs.pop();
        }
        if rel == "main.rs" {
            // The binary is a crate of its own; give it a name outside the library's tree.
            segs = vec!["<main>".into()];
        }
        out.insert(segs, f);
    }
    out
}

/// The code of a file before its test module, comments removed.
fn code_of(text: &str) -> String {
    let mut out = String::new();
    for line in text.lines() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            break;
        }
        let code = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        out.push_str(code);
        out.push('\n');
    }
    out
}

/// Every path a file's code names: each `use` tree expanded (`a::{b, c::d}` → `a::b`,
/// `a::c::d`), and every `crate::`/`super::`/`skyhaul::` path elsewhere in the code.
fn named_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    let heads = ["crate::", "super::", "skyhaul::", "self::"];
    // `use` statements first, then the remaining text for inline paths.
    let mut inline = String::new();
    while let Some(i) = find_use(rest) {
        inline.push_str(&rest[..i]);
        let stmt_end = rest[i..].find(';').map_or(rest.len(), |j| i + j);
        let stmt = &rest[i..stmt_end];
        let tree = stmt
            .trim_start()
            .trim_start_matches("pub(crate) ")
            .trim_start_matches("pub ");
        let tree = tree.trim_start_matches("use").trim();
        expand(tree, &mut Vec::new(), &mut out);
        rest = &rest[stmt_end.min(rest.len())..];
    }
    inline.push_str(rest);
    let b = inline.as_bytes();
    let mut i = 0;
    while i < b.len() {
        let at_word =
            i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b':');
        if let Some(h) = heads
            .iter()
            .find(|h| at_word && b[i..].starts_with(h.as_bytes()))
        {
            let mut j = i + h.len();
            while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_' || b[j] == b':') {
                j += 1;
            }
            let p: Vec<String> = inline[i..j]
                .split("::")
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect();
            out.push(p);
            i = j;
        } else {
            i += 1;
        }
    }
    out.retain(|p| heads.iter().any(|h| h.trim_end_matches(':') == p[0]));
    out
}

/// The byte offset of the next `use` statement at the start of a line.
fn find_use(s: &str) -> Option<usize> {
    let mut off = 0;
    for line in s.split_inclusive('\n') {
        let t = line.trim_start();
        let t2 = t
            .trim_start_matches("pub(crate) ")
            .trim_start_matches("pub ");
        if t2.starts_with("use ") {
            return Some(off + (line.len() - t.len()));
        }
        off += line.len();
    }
    None
}

/// Expands a `use` tree into paths.
fn expand(tree: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let n = prefix.len();
        prefix.extend(head);
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand(&inner[start..i], prefix, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand(&inner[start..], prefix, out);
        prefix.truncate(n);
    } else if !tree.is_empty() {
        let tree = tree.split(" as ").next().unwrap();
        let mut p = prefix.clone();
        p.extend(
            tree.split("::")
                .map(str::trim)
                .filter(|s| !s.is_empty())
                .map(String::from),
        );
        out.push(p);
    }
}

/// The module a path names from module `at`: its head resolved (`crate`, `super`, `self`,
/// `skyhaul` from outside the library), then as many segments as are modules. The library
/// root's own re-exports (`crate::Scenario`) are followed to the module they come from.
fn target(
    p: &[String],
    at: &[String],
    own: &BTreeMap<Vec<String>, String>,
    lib: &BTreeMap<Vec<String>, String>,
    lib_reexports: &BTreeMap<String, Vec<String>>,
) -> Option<String> {
    let (mods, mut m, mut segs): (&BTreeMap<Vec<String>, String>, Vec<String>, &[String]) =
        match p[0].as_str() {
            "skyhaul" => (lib, vec![], &p[1..]),
            "crate" => (own, vec![], &p[1..]),
            "self" => (own, at.to_vec(), &p[1..]),
            "super" => {
                // A module path ends in the file's own module (a mod.rs's is its folder's), so
                // each `super` drops one segment.
                let mut m = at.to_vec();
                let mut s = &p[..];
                while s.first().map(String::as_str) == Some("super") {
                    m.pop();
                    s = &s[1..];
                }
                (own, m, s)
            }
            _ => return None,
        };
    let in_lib = std::ptr::eq(mods, lib);
    while let Some(s) = segs.first() {
        let mut next = m.clone();
        next.push(s.clone());
        if mods.contains_key(&next) {
            m = next;
            segs = &segs[1..];
        } else {
            break;
        }
    }
    if m.is_empty() && in_lib {
        if let Some(r) = segs.first().and_then(|s| lib_reexports.get(s)) {
            m = r.clone();
        }
    }
    mods.get(&m).cloned()
}

/// The library root's `pub use a::b::{X, Y}` re-exports: name → the module it comes from.
fn lib_reexports(lib: &BTreeMap<Vec<String>, String>) -> BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(Path::new(ROOT).join("src/lib.rs")).unwrap();
    let mut out = BTreeMap::new();
    for line in code_of(&text)
        .lines()
        .filter(|l| l.trim_start().starts_with("pub use "))
    {
        let mut paths = Vec::new();
        expand(
            line.trim()
                .trim_start_matches("pub use ")
                .trim_end_matches(';'),
            &mut Vec::new(),
            &mut paths,
        );
        for p in paths {
            let mut m: Vec<String> = Vec::new();
            for s in &p[..p.len() - 1] {
                let mut n = m.clone();
                n.push(s.clone());
                if lib.contains_key(&n) {
                    m = n;
                }
            }
            out.insert(p.last().unwrap().clone(), m);
        }
    }
    out
}

/// Every file → file arrow of the library and the Python bindings, from the code.
fn arrows() -> BTreeSet<(String, String)> {
    let lib = modules("src");
    let py = modules("python/src");
    let re = lib_reexports(&lib);
    let mut out = BTreeSet::new();
    for own in [&lib, &py] {
        for (path, file) in own {
            let text = std::fs::read_to_string(Path::new(ROOT).join(file)).unwrap();
            for p in named_paths(&code_of(&text)) {
                if let Some(t) = target(&p, path, own, &lib, &re) {
                    if t != *file {
                        out.insert((file.clone(), t));
                    }
                }
            }
        }
    }
    out
}

/// The room of a library file: its top folder or file stem under src/ (`agents`, `layout`).
fn room(file: &str) -> Option<String> {
    let rel = file.strip_prefix("src/")?;
    let first = rel.split('/').next().unwrap();
    Some(first.trim_end_matches(".rs").to_string())
}

/// The layers of DESIGN.md's import rule: each backticked room of its numbered list, in
/// order (rooms of one item share its number).
fn layers() -> BTreeMap<String, usize> {
    let doc = read_design();
    let rule = doc
        .split_once("### The import rule")
        .expect("the import rule")
        .1;
    let mut out = BTreeMap::new();
    let mut n = 0;
    // Only the items' own text: a parenthesis (which may span lines) explains a room.
    let mut depth = 0;
    for line in rule.lines().take_while(|l| !l.starts_with("#")) {
        let t = line.trim_start();
        if depth == 0 && t.chars().next().is_some_and(|c| c.is_ascii_digit()) && t.contains(". ") {
            n += 1;
        }
        if n == 0 {
            continue;
        }
        let mut plain = String::new();
        for c in t.chars() {
            match c {
                '(' => depth += 1,
                ')' => depth -= 1,
                _ if depth == 0 => plain.push(c),
                _ => {}
            }
        }
        for (i, part) in plain.split('`').enumerate() {
            if i % 2 == 1 && !part.contains('/') && !part.contains(' ') {
                out.entry(part.trim_end_matches(".rs").to_string())
                    .or_insert(n);
            }
        }
        if t.is_empty() {
            // The list ends at its first blank line; the prose after it names rooms too.
            break;
        }
    }
    out
}

#[test]
fn imports_have_no_circle_and_run_down_the_layers() {
    let arrows = arrows();
    if std::env::var_os("SKYHAUL_SHOW_IMPORTS").is_some() {
        for (a, b) in &arrows {
            println!("{a} -> {b}");
        }
    }
    assert!(arrows.len() > 100, "only {} arrows read", arrows.len());
    // Circles between files: a file that reaches itself.
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in &arrows {
        next.entry(a).or_default().push(b);
    }
    let mut circles = Vec::new();
    for start in next.keys() {
        let mut seen = BTreeSet::new();
        let mut stack = vec![*start];
        while let Some(f) = stack.pop() {
            for &n in next.get(f).into_iter().flatten() {
                if n == *start {
                    circles.push(start.to_string());
                }
                if seen.insert(n) {
                    stack.push(n);
                }
            }
        }
    }
    circles.dedup();
    assert!(circles.is_empty(), "files in an import circle: {circles:?}");
    // Arrows between rooms run to an earlier layer, or are documented.
    let layers = layers();
    let mut back = BTreeSet::new();
    for (a, b) in &arrows {
        let (Some(ra), Some(rb)) = (room(a), room(b)) else {
            continue;
        };
        if ra == rb || ra == "lib" || ra == "main" {
            continue;
        }
        let la = *layers
            .get(&ra)
            .unwrap_or_else(|| panic!("room `{ra}` is in no layer of DESIGN.md's import rule"));
        let lb = *layers
            .get(&rb)
            .unwrap_or_else(|| panic!("room `{rb}` is in no layer of DESIGN.md's import rule"));
        if lb > la {
            back.insert((ra, rb, format!("{a} -> {b}")));
        }
    }
    let undocumented: Vec<_> = back
        .iter()
        .filter(|(a, b, _)| !BACK_UP.contains(&(a.as_str(), b.as_str())))
        .map(|(_, _, why)| why.clone())
        .collect();
    assert!(
        undocumented.is_empty(),
        "arrows back up the layers: {undocumented:?}"
    );
    let doc = read_design();
    for (a, b) in BACK_UP {
        assert!(
            back.iter().any(|(x, y, _)| x == a && y == b),
            "the documented arrow back up `{a}` → `{b}` no longer exists: take it out of BACK_UP and DESIGN.md"
        );
        assert!(
            doc.contains(&format!("`{a}` → `{b}`")),
            "DESIGN.md does not name the arrow `{a}` → `{b}`"
        );
    }
    check_generated("room arrows", &room_arrows(&arrows));
}

/// The arrows between rooms, one line per room: what it imports.
fn room_arrows(arrows: &BTreeSet<(String, String)>) -> String {
    let mut by: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, b) in arrows {
        let ra = room(a).unwrap_or_else(|| "python".into());
        if let Some(rb) = room(b) {
            if ra != rb {
                by.entry(ra).or_default().insert(rb);
            }
        }
    }
    let mut out = String::from("```\n");
    for (a, bs) in &by {
        let list: Vec<&str> = bs.iter().map(String::as_str).collect();
        out.push_str(&format!("{a} -> {}\n", list.join(", ")));
    }
    out.push_str("```\n");
    out
}

#[test]
fn import_reader_resolves_use_trees_and_inline_paths() {
    let code = "use super::{dqn::Dqn, env::{Env, MOVES}};\nuse crate::layout::PAPER_UAVS as UAVS;\nfn f() { crate::io::write(); }\n";
    let p = named_paths(code);
    let s: Vec<String> = p.iter().map(|p| p.join("::")).collect();
    assert!(s.contains(&"super::dqn::Dqn".to_string()), "{s:?}");
    assert!(s.contains(&"super::env::MOVES".to_string()), "{s:?}");
    assert!(
        s.contains(&"crate::layout::PAPER_UAVS".to_string()),
        "{s:?}"
    );
    assert!(s.contains(&"crate::io::write".to_string()), "{s:?}");
    // The real tree: a file known to import another is read so.
    let a = arrows();
    assert!(
        a.contains(&("src/agents/decrl.rs".into(), "src/agents/env.rs".into())),
        "decrl.rs -> env.rs not read"
    );
    assert!(
        a.contains(&("src/main.rs".into(), "src/cli.rs".into())),
        "main.rs -> cli.rs not read"
    );
}
