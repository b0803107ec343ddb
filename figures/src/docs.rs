//! The docs' figure tables: a line `<!-- figures: NAME -->` marks the table
//! that follows it (its lines start with `|`) as the one [`tables::build`]
//! writes under that name.

use crate::tables;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const MARKER_START: &str = "<!-- figures: ";
const MARKER_END: &str = " -->";

/// A marked table in a doc: its name and the range of its lines.
struct Marked {
    name: String,
    line: usize,
    table: std::ops::Range<usize>,
}

fn markdown_files(root: &Path) -> Result<Vec<PathBuf>, String> {
    let docs = root.join("docs");
    let mut files = vec![root.join("README.md")];
    let entries = std::fs::read_dir(&docs).map_err(|e| format!("{}: {e}", docs.display()))?;
    let mut inside: Vec<PathBuf> = entries
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .collect();
    inside.sort();
    files.extend(inside);
    Ok(files)
}

fn marked_tables(lines: &[&str]) -> Vec<Marked> {
    let mut marked = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = line
            .trim()
            .strip_prefix(MARKER_START)
            .and_then(|rest| rest.strip_suffix(MARKER_END))
        else {
            continue;
        };
        let start = i + 1;
        let end = start
            + lines[start..]
                .iter()
                .take_while(|l| l.starts_with('|'))
                .count();
        marked.push(Marked {
            name: name.trim().to_string(),
            line: i + 1,
            table: start..end,
        });
    }
    marked
}

/// Builds every table the docs mark (only `only`, if given), then writes
/// them into the docs, or with `check` compares them and fails when any
/// differs, showing each. Returns what was done.
pub fn update(root: &Path, only: Option<&str>, check: bool) -> Result<String, String> {
    let files = markdown_files(root)?;
    let mut texts = Vec::new();
    let mut wanted = BTreeSet::new();
    for path in &files {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let lines: Vec<&str> = text.lines().collect();
        for marked in marked_tables(&lines) {
            if !tables::names().any(|name| name == marked.name) {
                return Err(format!(
                    "{}:{}: no table is named {:?}; the names are {}",
                    path.display(),
                    marked.line,
                    marked.name,
                    tables::names().collect::<Vec<_>>().join(", ")
                ));
            }
            wanted.insert(marked.name.clone());
        }
        texts.push(text);
    }
    if only.is_none() {
        if let Some(unused) = tables::names().find(|n| !wanted.contains(*n)) {
            return Err(format!("the table {unused:?} is marked in no doc"));
        }
    }
    let mut built = BTreeMap::new();
    let mut report = String::new();
    for name in wanted
        .iter()
        .filter(|n| only.is_none_or(|o| o == n.as_str()))
    {
        let started = std::time::Instant::now();
        let table = tables::build(name).map_err(|e| format!("table {name}: {e}"))?;
        let _ = writeln!(
            report,
            "{name}: built in {:.1} s",
            started.elapsed().as_secs_f64()
        );
        built.insert(name.clone(), table);
    }
    let mut drifted = String::new();
    for (path, text) in files.iter().zip(&texts) {
        let (updated, drifts) = splice(text, &built);
        for (line, name, old, new) in drifts {
            let _ = writeln!(
                drifted,
                "{}:{line}: table {name} differs from what the code gives\n--- in the doc\n{old}\n+++ from the code\n{new}\n",
                path.display(),
            );
        }
        if !check && &updated != text {
            std::fs::write(path, &updated).map_err(|e| format!("{}: {e}", path.display()))?;
            let _ = writeln!(report, "wrote {}", path.display());
        }
    }
    if check && !drifted.is_empty() {
        return Err(format!(
            "{drifted}the docs' figures are not the code's: run `cargo run --release -p ftc-figures` and commit the tables"
        ));
    }
    if check {
        let _ = writeln!(report, "every marked table is what the code gives");
    }
    Ok(report)
}

/// A table that differs from the one built: where its marker is, its name,
/// the doc's lines and the built ones.
type Drift = (usize, String, String, String);

/// `text` with each marked table that `built` has replaced by it, and the
/// tables that differed.
fn splice(text: &str, built: &BTreeMap<String, String>) -> (String, Vec<Drift>) {
    let lines: Vec<&str> = text.lines().collect();
    let mut out: Vec<&str> = Vec::new();
    let mut drifts = Vec::new();
    let mut next = 0;
    for marked in marked_tables(&lines) {
        out.extend(&lines[next..marked.table.start]);
        next = marked.table.end;
        let old = &lines[marked.table.clone()];
        let Some(table) = built.get(&marked.name) else {
            out.extend(old);
            continue;
        };
        let new: Vec<&str> = table.lines().collect();
        if old != new.as_slice() {
            drifts.push((
                marked.line,
                marked.name.clone(),
                old.join("\n"),
                new.join("\n"),
            ));
        }
        out.extend(new);
    }
    out.extend(&lines[next..]);
    let mut spliced = out.join("\n");
    if text.ends_with('\n') {
        spliced.push('\n');
    }
    (spliced, drifts)
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# A doc\n\n<!-- figures: t -->\n| a |\n|---|\n| 1 |\n\ntext after\n<!-- figures: u -->\n| b |\n";

    #[test]
    fn a_marked_table_is_replaced_and_nothing_else() {
        let built = BTreeMap::from([("t".to_string(), "| a |\n|---|\n| 2 |\n".to_string())]);
        let (spliced, drifts) = splice(DOC, &built);
        assert_eq!(
            spliced,
            "# A doc\n\n<!-- figures: t -->\n| a |\n|---|\n| 2 |\n\ntext after\n<!-- figures: u -->\n| b |\n"
        );
        assert_eq!(drifts.len(), 1);
        assert_eq!(drifts[0].0, 3);
        assert_eq!(drifts[0].1, "t");
    }

    #[test]
    fn a_table_as_built_is_no_drift() {
        let built = BTreeMap::from([("t".to_string(), "| a |\n|---|\n| 1 |\n".to_string())]);
        let (spliced, drifts) = splice(DOC, &built);
        assert_eq!(spliced, DOC);
        assert!(drifts.is_empty());
    }
}
