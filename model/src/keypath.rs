//! Dotted configuration keys over TOML trees: the one implementation of `a.b[2].c` paths used
//! by the scenario, both FMUs and the job files (design §16).
//!
//! A key is segments joined by `.`; a segment may end in one `[i]` (0-based) that indexes an
//! array. Everything here works on [`toml::Table`] and knows no schema: the scenario, the FMU
//! variable tables and the jobs add their own meaning on top.

use toml::{Table, Value};

/// Why a path could not be resolved or written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PathError {
    /// A segment is malformed (`a[x]`, `a[`, empty).
    Syntax,
    /// No such key (or a segment that should be a table is not one).
    Missing,
    /// An array index at or past the end.
    Index { index: usize, len: usize },
}

/// One segment of a key: a name and an optional array index.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Segment<'a> {
    pub name: &'a str,
    pub index: Option<usize>,
}

/// Parses one segment: `name` or `name[i]`.
pub fn segment(seg: &str) -> Result<Segment<'_>, PathError> {
    let (name, index) = match seg.find('[') {
        None => (seg, None),
        Some(open) => {
            let inner = seg[open + 1..].strip_suffix(']').ok_or(PathError::Syntax)?;
            let i = inner.parse().map_err(|_| PathError::Syntax)?;
            (&seg[..open], Some(i))
        }
    };
    if name.is_empty() {
        return Err(PathError::Syntax);
    }
    Ok(Segment { name, index })
}

/// Parses a whole key into its segments.
pub fn segments(key: &str) -> Result<Vec<Segment<'_>>, PathError> {
    key.split('.').map(segment).collect()
}

/// `prefix.key`, or `key` when the prefix is empty.
pub fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

/// The key without any array index (`a.b[2]` → `a.b`).
pub fn without_index(key: &str) -> &str {
    match key.find('[') {
        Some(i) => &key[..i],
        None => key,
    }
}

/// The value at a dotted key, if it exists.
pub fn get<'a>(tree: &'a Table, key: &str) -> Option<&'a Value> {
    let segs = segments(key).ok()?;
    let mut table = tree;
    for (n, seg) in segs.iter().enumerate() {
        let mut v = table.get(seg.name)?;
        if let Some(i) = seg.index {
            v = v.as_array()?.get(i)?;
        }
        if n + 1 == segs.len() {
            return Some(v);
        }
        table = v.as_table()?;
    }
    None
}

/// The slot at a dotted key. With `create`, missing tables along the way and a missing last
/// name (without an index) are created (the last as an empty table, to be overwritten).
fn slot<'a>(tree: &'a mut Table, key: &str, create: bool) -> Result<&'a mut Value, PathError> {
    let segs = segments(key)?;
    let mut table = tree;
    for (n, seg) in segs.iter().enumerate() {
        let last = n + 1 == segs.len();
        if create && seg.index.is_none() && !table.contains_key(seg.name) {
            table.insert(seg.name.to_string(), Value::Table(Table::new()));
        }
        let mut v = table.get_mut(seg.name).ok_or(PathError::Missing)?;
        if let Some(i) = seg.index {
            let arr = v.as_array_mut().ok_or(PathError::Missing)?;
            let len = arr.len();
            v = arr.get_mut(i).ok_or(PathError::Index { index: i, len })?;
        }
        if last {
            return Ok(v);
        }
        table = v.as_table_mut().ok_or(PathError::Missing)?;
    }
    Err(PathError::Syntax)
}

/// Replaces the value at an existing dotted key.
pub fn replace(tree: &mut Table, key: &str, value: Value) -> Result<(), PathError> {
    *slot(tree, key, false)? = value;
    Ok(())
}

/// Removes the value at a dotted key of tables (no array index) and returns it.
pub fn remove(tree: &mut Table, key: &str) -> Option<Value> {
    let segs = segments(key).ok()?;
    if segs.iter().any(|s| s.index.is_some()) {
        return None;
    }
    let (last, parents) = segs.split_last()?;
    let mut table = tree;
    for seg in parents {
        table = table.get_mut(seg.name)?.as_table_mut()?;
    }
    table.remove(last.name)
}

/// Writes the value at a dotted key, creating missing tables on the way (array elements must
/// exist). `adapt` sees the old value, if any, and the new one, and returns what to store.
pub fn set_with<E>(
    tree: &mut Table,
    key: &str,
    value: Value,
    adapt: impl FnOnce(Option<&Value>, Value) -> Result<Value, E>,
    path_error: impl FnOnce(PathError) -> E,
) -> Result<(), E> {
    let existed = get(tree, key).is_some();
    let s = slot(tree, key, true).map_err(path_error)?;
    let old = if existed { Some(&*s) } else { None };
    let v = adapt(old, value)?;
    *s = v;
    Ok(())
}

/// Merges `over` into `base` key by key: tables merge recursively, anything else replaces.
/// `leaf` is called for every replaced or added non-table value with its dotted key, the old
/// value (if any) and the new one, and returns what to store.
pub fn merge_with<E>(
    base: &mut Table,
    over: Table,
    prefix: &str,
    leaf: &mut impl FnMut(&str, Option<&Value>, Value) -> Result<Value, E>,
) -> Result<(), E> {
    for (k, v) in over {
        let path = join(prefix, &k);
        match (base.get_mut(&k), v) {
            (Some(Value::Table(b)), Value::Table(o)) => merge_with(b, o, &path, leaf)?,
            (old, v) => {
                let v = leaf(&path, old.as_deref(), v)?;
                base.insert(k, v);
            }
        }
    }
    Ok(())
}

/// Merges `over` into `base`: tables merge key by key, anything else replaces.
pub fn merge(base: &mut Table, over: Table) {
    let r: Result<(), std::convert::Infallible> = merge_with(base, over, "", &mut |_, _, v| Ok(v));
    let Ok(()) = r;
}

/// Which leaves [`flatten`] lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leaves {
    /// Scalars, and the elements of arrays of scalars as `key[i]`; arrays holding arrays or
    /// tables (waypoints, offsets, rule tables) are left out.
    Scalars,
    /// Every non-table, non-array value, descending into every array as `key[i]`.
    All,
}

/// Every leaf of a tree as (dotted key, value), in the tree's order.
pub fn flatten(tree: &Table, leaves: Leaves) -> Vec<(String, Value)> {
    let mut out = Vec::new();
    for (k, v) in tree {
        walk(k, v, leaves, &mut out);
    }
    out
}

fn walk(key: &str, v: &Value, leaves: Leaves, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Table(t) => {
            for (k, v) in t {
                walk(&join(key, k), v, leaves, out);
            }
        }
        Value::Array(a) => {
            let nested = a
                .iter()
                .any(|x| matches!(x, Value::Array(_) | Value::Table(_)));
            if leaves == Leaves::Scalars && nested {
                return;
            }
            for (i, x) in a.iter().enumerate() {
                walk(&format!("{key}[{i}]"), x, leaves, out);
            }
        }
        other => out.push((key.to_string(), other.clone())),
    }
}

/// Parses the text of one value as TOML (`2.5`, `true`, `"pid"`, `[1, 2]`); text that is no
/// TOML value (a bare word such as `pid`) is taken as a string.
pub fn parse_value(text: &str) -> Value {
    match toml::from_str::<Table>(&format!("v = {text}")) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| Value::String(text.to_string())),
        Err(_) => Value::String(text.to_string()),
    }
}

/// "a number", "a string", … for messages.
pub fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "true or false",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> Table {
        toml::from_str(
            "a = 1\n[b]\nc = [1.0, 2.0]\nw = [[0.0, 1.0], [2.0, 3.0]]\n[b.d]\ne = \"x\"\n",
        )
        .unwrap()
    }

    #[test]
    fn segments_parse_names_and_indices() {
        assert_eq!(
            segment("c[12]"),
            Ok(Segment {
                name: "c",
                index: Some(12)
            })
        );
        assert_eq!(segment("c[x]"), Err(PathError::Syntax));
        assert_eq!(segment("c[1"), Err(PathError::Syntax));
        assert_eq!(segment("[1]"), Err(PathError::Syntax));
        assert_eq!(without_index("b.c[1]"), "b.c");
    }

    #[test]
    fn get_follows_tables_and_indices() {
        let t = tree();
        assert_eq!(get(&t, "a"), Some(&Value::Integer(1)));
        assert_eq!(get(&t, "b.c[1]"), Some(&Value::Float(2.0)));
        assert_eq!(
            get(&t, "b.w[1]")
                .and_then(|v| v.as_array())
                .map(|a| a.len()),
            Some(2)
        );
        assert_eq!(get(&t, "b.d.e"), Some(&Value::String("x".into())));
        assert_eq!(get(&t, "b.c[2]"), None);
        assert_eq!(get(&t, "a.b"), None);
        assert_eq!(get(&t, "nothing"), None);
    }

    #[test]
    fn replace_needs_an_existing_key_and_set_creates_tables() {
        let mut t = tree();
        replace(&mut t, "b.c[0]", Value::Float(5.0)).unwrap();
        assert_eq!(get(&t, "b.c[0]"), Some(&Value::Float(5.0)));
        assert_eq!(
            replace(&mut t, "b.c[3]", Value::Float(5.0)),
            Err(PathError::Index { index: 3, len: 2 })
        );
        assert_eq!(
            replace(&mut t, "b.z", Value::Float(5.0)),
            Err(PathError::Missing)
        );
        let r: Result<(), PathError> = set_with(
            &mut t,
            "n.m.k",
            Value::Integer(3),
            |old, v| {
                assert!(old.is_none());
                Ok(v)
            },
            |e| e,
        );
        r.unwrap();
        assert_eq!(get(&t, "n.m.k"), Some(&Value::Integer(3)));
        let r: Result<(), PathError> = set_with(
            &mut t,
            "a",
            Value::Integer(4),
            |old, v| {
                assert_eq!(old, Some(&Value::Integer(1)));
                Ok(v)
            },
            |e| e,
        );
        r.unwrap();
        assert_eq!(get(&t, "a"), Some(&Value::Integer(4)));
    }

    #[test]
    fn merge_replaces_leaves_and_reports_them() {
        let mut t = tree();
        let over: Table = toml::from_str("a = 2\n[b.d]\ne = \"y\"\nf = true\n").unwrap();
        let mut seen = Vec::new();
        let r: Result<(), ()> = merge_with(&mut t, over, "", &mut |k, old, v| {
            seen.push((k.to_string(), old.is_some()));
            Ok(v)
        });
        r.unwrap();
        assert_eq!(
            seen,
            [
                ("a".to_string(), true),
                ("b.d.e".to_string(), true),
                ("b.d.f".to_string(), false)
            ]
        );
        assert_eq!(get(&t, "b.c[1]"), Some(&Value::Float(2.0)));
        assert_eq!(get(&t, "b.d.f"), Some(&Value::Boolean(true)));
    }

    #[test]
    fn flatten_lists_scalar_leaves_or_all() {
        let t = tree();
        let keys = |l| {
            flatten(&t, l)
                .into_iter()
                .map(|(k, _)| k)
                .collect::<Vec<_>>()
        };
        assert_eq!(keys(Leaves::Scalars), ["a", "b.c[0]", "b.c[1]", "b.d.e"]);
        assert_eq!(
            keys(Leaves::All),
            [
                "a",
                "b.c[0]",
                "b.c[1]",
                "b.d.e",
                "b.w[0][0]",
                "b.w[0][1]",
                "b.w[1][0]",
                "b.w[1][1]"
            ]
        );
    }

    #[test]
    fn values_parse_as_toml_or_bare_words() {
        assert_eq!(parse_value("2.5"), Value::Float(2.5));
        assert_eq!(parse_value("pid"), Value::String("pid".into()));
        assert_eq!(parse_value("\"pid\""), Value::String("pid".into()));
        assert_eq!(
            parse_value("[1, 2]"),
            Value::Array(vec![Value::Integer(1), Value::Integer(2)])
        );
    }
}
