//! Finding a log's channel by a map's selector (exact name, then without the
//! bracketed unit, then ignoring case and spacing; a miss suggests the nearest names).

use super::{Selector, normalise};
use anyhow::bail;

use crate::log::{Channel, Log, split_unit};

/// The index of the channel a selector names. Matches the exact name, then the
/// name without its bracketed unit, then the same ignoring case and spacing.
pub fn find_channel(log: &Log, sel: &Selector) -> anyhow::Result<usize> {
    let in_group = |c: &Channel| match &sel.group {
        Some(g) => c.group.as_deref() == Some(g.as_str()),
        None => true,
    };
    let want = sel.name.trim();
    let want_bare = split_unit(want).0;
    let qualified_eq = |c: &Channel| {
        c.group
            .as_ref()
            .is_some_and(|g| format!("{g}/{}", c.name) == want)
    };
    let tests: [&dyn Fn(&Channel) -> bool; 4] = [
        &|c: &Channel| c.name.trim() == want,
        // `group/channel` in one string (TDMS), when no group is given apart.
        &|c: &Channel| sel.group.is_none() && qualified_eq(c),
        &|c: &Channel| split_unit(&c.name).0 == want_bare,
        &|c: &Channel| normalise(split_unit(&c.name).0) == normalise(want_bare),
    ];
    for t in tests {
        let hits: Vec<usize> = (0..log.channels.len())
            .filter(|&i| in_group(&log.channels[i]) && t(&log.channels[i]))
            .collect();
        match hits.len() {
            0 => continue,
            1 => return Ok(hits[0]),
            _ => {
                let groups: Vec<String> = hits
                    .iter()
                    .map(|&i| format!("\"{}\"", log.channels[i].group.clone().unwrap_or_default()))
                    .collect();
                bail!(
                    "{}: channel {sel} is ambiguous: it is in {}; add `group = ...` (the sheet or TDMS group) to the map or pass --sheet",
                    log.source,
                    groups.join(", ")
                );
            }
        }
    }
    let names: Vec<String> = log.channels.iter().map(qualified).collect();
    let want_norm = normalise(want_bare);
    let best = log
        .channels
        .iter()
        .zip(&names)
        .map(|(c, n)| {
            (
                edit_distance(&normalise(split_unit(&c.name).0), &want_norm),
                n,
            )
        })
        .min_by_key(|(d, _)| *d);
    let hint = match best {
        Some((d, n)) if d <= (want.len() / 2).max(3) => format!("; did you mean {n}?"),
        _ => String::new(),
    };
    bail!(
        "{}: no channel {sel}{hint} (the log has: {}; see `loadercal inspect`)",
        log.source,
        names.join(", ")
    )
}

fn qualified(c: &Channel) -> String {
    match &c.group {
        Some(g) => format!("\"{g}/{}\"", c.name),
        None => format!("\"{}\"", c.name),
    }
}

/// Levenshtein distance in characters.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}
