//! `base =` inheritance between config files.
//!
//! A file that starts with `base = "recipe.toml"` inherits that file (a path relative to
//! its own folder), which may name a base of its own. The chain is merged from the root
//! base to the file: tables merge key by key, and any other value (arrays included) set
//! lower in the chain replaces the base's whole. A cycle, or a chain deeper than
//! [`MAX_DEPTH`], is refused with the files named.
//!
//! Every file is first read on its own as the settings type `T` (the training
//! [`Config`](super::Config)), so an unknown key or a wrong type is named with its file and
//! line; the merged result is then checked as a whole, and a
//! bad value is named with the file of the chain that set it.

use std::path::{Component, Path, PathBuf};

use serde::de::DeserializeOwned;

use crate::error::Error;
use crate::settings::from_toml;

/// The key that names a file's base.
pub const BASE_KEY: &str = "base";
/// Most files in one chain (a guard against a cycle through differently spelt paths).
pub const MAX_DEPTH: usize = 16;

/// Reads the text of one file of a chain: from disk ([`read_disk`]), or from the configs
/// compiled into the binary ([`crate::bundled::read_config`]).
pub type Reader<'a> = &'a dyn Fn(&Path) -> Result<String, Error>;

/// [`Reader`] of files on disk.
pub fn read_disk(path: &Path) -> Result<String, Error> {
    crate::files::read_text(path, "cannot read config")
}

/// One file of a chain: the name messages give it and its table, without `base`.
#[derive(Clone, Debug)]
pub struct Link {
    pub name: String,
    pub table: toml::Table,
}

/// A resolved chain, root base first, the file asked for last.
#[derive(Clone, Debug)]
pub struct Chain {
    pub links: Vec<Link>,
}

impl Chain {
    /// `path` and its bases, each read with `read` and checked on its own as a `T`.
    pub fn resolve<T: DeserializeOwned>(path: &Path, read: Reader) -> Result<Chain, Error> {
        let mut links: Vec<Link> = Vec::new();
        let mut seen: Vec<PathBuf> = Vec::new();
        let mut at = normalize(path);
        loop {
            if let Some(i) = seen.iter().position(|p| *p == at) {
                let mut names: Vec<String> = seen[i..].iter().map(|p| shown(p)).collect();
                names.push(shown(&at));
                return Err(Error::Config {
                    file: shown(path),
                    msg: format!("`base =` makes a cycle: {}", names.join(" -> ")),
                });
            }
            if seen.len() == MAX_DEPTH {
                return Err(Error::Config {
                    file: shown(path),
                    msg: format!("`base =` chain longer than {MAX_DEPTH} files"),
                });
            }
            let name = shown(&at);
            let text = read(&at).map_err(|e| match links.last() {
                Some(child) => Error::Config {
                    file: child.name.clone(),
                    msg: format!("its base {name}: {e}"),
                },
                None => e,
            })?;
            let (table, base) = read_link::<T>(&text, &name)?;
            seen.push(at.clone());
            links.push(Link { name, table });
            match base {
                None => break,
                Some(b) => at = normalize(&at.parent().unwrap_or(Path::new("")).join(b)),
            }
        }
        links.reverse();
        Ok(Chain { links })
    }

    /// A chain of one text that is not read from a file: `base =` is refused, since there
    /// is no folder to find the base in.
    pub fn single<T: DeserializeOwned>(text: &str, name: &str) -> Result<Chain, Error> {
        let (table, base) = read_link::<T>(text, name)?;
        if let Some(b) = base {
            return Err(Error::Config {
                file: name.into(),
                msg: format!("`base = \"{b}\"` needs the config to be read from a file"),
            });
        }
        Ok(Chain {
            links: vec![Link {
                name: name.into(),
                table,
            }],
        })
    }

    /// The file asked for, and its bases after it when it has any (`fast.toml (base
    /// recipe.toml)`).
    pub fn label(&self) -> String {
        let mut names = self.links.iter().rev().map(|l| l.name.as_str());
        let leaf = names.next().unwrap_or("config");
        let bases: Vec<&str> = names.collect();
        match bases.is_empty() {
            true => leaf.to_string(),
            false => format!("{leaf} (base {})", bases.join(" <- ")),
        }
    }

    /// The names of the files, root base first.
    pub fn files(&self) -> Vec<&str> {
        self.links.iter().map(|l| l.name.as_str()).collect()
    }

    /// Every link merged into one table, root base first.
    pub fn merged(&self) -> toml::Table {
        let mut out = toml::Table::new();
        for l in &self.links {
            merge(&mut out, l.table.clone());
        }
        out
    }

    /// The file whose value of dotted `key` the merged table holds (the last in the chain
    /// that sets it, or sets a table above it).
    pub fn origin(&self, key: &str) -> Option<&str> {
        let parts: Vec<&str> = key.split('.').collect();
        self.links
            .iter()
            .rev()
            .find(|l| sets(&l.table, &parts))
            .map(|l| l.name.as_str())
    }
}

/// Merges `over` into `into`: tables key by key, every other value replaces.
pub fn merge(into: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (into.get_mut(&k), v) {
            (Some(toml::Value::Table(a)), toml::Value::Table(b)) => merge(a, b),
            (_, v) => {
                into.insert(k, v);
            }
        }
    }
}

/// Whether `table` sets the dotted key `parts` or a value on its path.
fn sets(table: &toml::Table, parts: &[&str]) -> bool {
    let Some((first, rest)) = parts.split_first() else {
        return true;
    };
    match table.get(*first) {
        None => false,
        Some(toml::Value::Table(t)) => sets(t, rest),
        Some(_) => true,
    }
}

/// One file's table without `base`, and its base, after checking the file alone as a
/// `T` (unknown keys and wrong types, named with their line).
fn read_link<T: DeserializeOwned>(
    text: &str,
    name: &str,
) -> Result<(toml::Table, Option<String>), Error> {
    let mut table: toml::Table = from_toml(text, name)?;
    let base = match table.remove(BASE_KEY) {
        None => None,
        Some(toml::Value::String(s)) if !s.trim().is_empty() => Some(s),
        Some(v) => {
            return Err(Error::Config {
                file: name.into(),
                msg: format!("{BASE_KEY} = {v}: expected the base file's path as a string"),
            });
        }
    };
    from_toml::<T>(&without_base_line(text, base.is_some()), name)?;
    Ok((table, base))
}

/// `text` with the top-level `base = …` line blanked (line numbers kept), so that the rest
/// can be read as the settings type, which has no such key.
fn without_base_line(text: &str, has_base: bool) -> String {
    #[derive(serde::Deserialize)]
    struct BaseOnly {
        base: Option<toml::Spanned<toml::Value>>,
    }
    let span = match has_base {
        true => toml::from_str::<BaseOnly>(text)
            .ok()
            .and_then(|b| b.base)
            .map(|s| s.span()),
        false => None,
    };
    let Some(span) = span else {
        return text.to_string();
    };
    let start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let blank: String = text[start..span.end]
        .chars()
        .map(|c| if c == '\n' { '\n' } else { ' ' })
        .collect();
    format!("{}{blank}{}", &text[..start], &text[span.end..])
}

/// `p` with `.` and `a/..` removed, so that one file has one name in a chain.
fn normalize(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

fn shown(p: &Path) -> String {
    p.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use std::collections::HashMap;

    fn reader(files: &[(&str, &str)]) -> impl Fn(&Path) -> Result<String, Error> {
        let map: HashMap<PathBuf, String> = files
            .iter()
            .map(|(p, t)| (PathBuf::from(p), t.to_string()))
            .collect();
        move |p: &Path| {
            map.get(p).cloned().ok_or_else(|| Error::Io {
                path: p.display().to_string(),
                what: "cannot read config".into(),
                source: std::io::Error::from(std::io::ErrorKind::NotFound),
            })
        }
    }

    #[test]
    fn tables_merge_key_by_key_and_arrays_are_replaced_whole() {
        let read = reader(&[
            (
                "c/a.toml",
                "[env]\nnum_envs = 8\nseed = 3\n[env.command]\nvx = [0.3, 2.0]\nwz = [-1.0, 1.0]\n\
                 [ppo]\nhidden = [64, 64, 64]\n",
            ),
            (
                "c/b.toml",
                "base = \"a.toml\"\n[env.command]\nvx = [0.5, 1.0]\n",
            ),
            (
                "c/d/c.toml",
                "base = \"../b.toml\"\n[env]\nseed = 9\n[ppo]\nhidden = [32]\n",
            ),
        ]);
        let chain = Chain::resolve::<Config>(Path::new("c/d/c.toml"), &read).unwrap();
        assert_eq!(chain.files(), ["c/a.toml", "c/b.toml", "c/d/c.toml"]);
        let t = chain.merged();
        let env = t["env"].as_table().unwrap();
        assert_eq!(env["num_envs"].as_integer(), Some(8));
        assert_eq!(env["seed"].as_integer(), Some(9));
        let cmd = env["command"].as_table().unwrap();
        let vx = [0.5, 1.0].map(toml::Value::Float).to_vec();
        assert_eq!(cmd["vx"], toml::Value::Array(vx));
        assert_eq!(cmd["wz"].as_array().unwrap().len(), 2);
        // An array is replaced whole, not element by element.
        let hidden = t["ppo"]["hidden"].as_array().unwrap();
        assert_eq!(hidden, &vec![toml::Value::Integer(32)]);
        assert_eq!(chain.origin("env.seed"), Some("c/d/c.toml"));
        assert_eq!(chain.origin("env.command.vx"), Some("c/b.toml"));
        assert_eq!(chain.origin("env.num_envs"), Some("c/a.toml"));
        assert_eq!(chain.origin("ppo.hidden"), Some("c/d/c.toml"));
        assert_eq!(chain.origin("ppo.iterations"), None);
        assert_eq!(chain.label(), "c/d/c.toml (base c/b.toml <- c/a.toml)");
    }

    #[test]
    fn a_cycle_is_refused_with_its_files() {
        let read = reader(&[
            ("a.toml", "base = \"b.toml\"\n"),
            ("b.toml", "base = \"./a.toml\"\n"),
        ]);
        let e = Chain::resolve::<Config>(Path::new("a.toml"), &read)
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "a.toml: `base =` makes a cycle: a.toml -> b.toml -> a.toml"
        );
        let own = reader(&[("s.toml", "base = \"s.toml\"\n")]);
        let e = Chain::resolve::<Config>(Path::new("s.toml"), &own)
            .unwrap_err()
            .to_string();
        assert!(e.contains("cycle: s.toml -> s.toml"), "{e}");
    }

    #[test]
    fn each_file_is_checked_alone_with_its_line() {
        let read = reader(&[
            ("a.toml", "[env]\n\nnum_envz = 8\n"),
            ("b.toml", "# comment\nbase = \"a.toml\"\n[env]\nseed = 1\n"),
            ("c.toml", "base = \"b.toml\"\n[ppo]\nhiden = [4]\n"),
            ("d.toml", "base = \"gone.toml\"\n"),
            ("e.toml", "base = 3\n"),
        ]);
        let e = Chain::resolve::<Config>(Path::new("b.toml"), &read)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("a.toml: unknown field `num_envz`"), "{e}");
        assert!(e.ends_with("(line 3)"), "{e}");
        let e = Chain::resolve::<Config>(Path::new("c.toml"), &read)
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("c.toml: unknown field `hiden`"), "{e}");
        assert!(e.ends_with("(line 3)"), "{e}");
        let e = Chain::resolve::<Config>(Path::new("d.toml"), &read)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("d.toml: its base gone.toml: gone.toml: cannot read config"),
            "{e}"
        );
        let e = Chain::resolve::<Config>(Path::new("e.toml"), &read)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("expected the base file's path as a string"),
            "{e}"
        );
    }

    #[test]
    fn a_text_not_read_from_a_file_cannot_have_a_base() {
        let e = Chain::single::<Config>("base = \"r.toml\"\n", "text").unwrap_err();
        assert!(
            e.to_string()
                .contains("needs the config to be read from a file")
        );
    }
}
