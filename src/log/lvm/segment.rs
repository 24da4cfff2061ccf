//! The segments of an .lvm body: a segment's name row and its block of channels
//! (new or reused by name), its data rows (X columns per channel or one shared),
//! and the comments and properties a segment ends with.

use super::*;

impl<'a> Reader<'a> {
    /// Reads the name row (if any) after a segment header and sets up or reuses a block.
    pub(super) fn start_segment(&mut self, header: SegHeader) -> Result<(), LvmError> {
        self.segments += 1;
        // Name row: the next non-blank line if its cells are not all numbers.
        while self.pos < self.lines.len() && self.is_blank(self.lines[self.pos]) {
            self.pos += 1;
        }
        let mut names: Vec<String> = Vec::new();
        if self.pos < self.lines.len() {
            let line = self.lines[self.pos];
            let has_text = self
                .cells(line)
                .map(str::trim)
                .any(|c| !c.is_empty() && self.parse_number(c).is_none());
            if has_text {
                names = self.cells(line).map(|c| c.trim().to_string()).collect();
                self.pos += 1;
            }
        }
        while names.last().is_some_and(|n| n.is_empty()) {
            names.pop();
        }
        let first_data = self.lines.get(self.pos).copied().unwrap_or("");
        let data_width = self.cells(first_data).count();
        let mode = self.mode;
        let comment_at = names.iter().rposition(|n| n == "Comment");
        // Columns of Y channels and their X columns.
        let width = comment_at.unwrap_or(names.len().max(data_width));
        let widest = header
            .tags
            .iter()
            .map(|(_, c)| c.len())
            .chain([names.len(), data_width])
            .max()
            .unwrap_or(0);
        let n = match (header.channels, mode) {
            (Some(n), _) if n > widest => {
                return Err(self.format_err(
                    header.line,
                    format!(
                        "Channels is {n}, but no line of the segment has more than {widest} cells"
                    ),
                ));
            }
            (Some(n), _) => n,
            (None, XMode::Multi) => width / 2,
            (None, XMode::One | XMode::No) => width.saturating_sub(1),
            (None, XMode::Absent) => width,
        };
        let (y_cols, x_cols): (Vec<usize>, Vec<Option<usize>>) = match mode {
            XMode::One => ((1..=n).collect(), vec![Some(0); n]),
            XMode::No => ((1..=n).collect(), vec![None; n]),
            XMode::Multi => (
                (0..n).map(|k| 2 * k + 1).collect(),
                (0..n).map(|k| Some(2 * k)).collect(),
            ),
            XMode::Absent => ((0..n).collect(), vec![None; n]),
        };
        let key: Vec<String> = y_cols
            .iter()
            .map(|&c| names.get(c).cloned().unwrap_or_default())
            .collect();
        let header_line = header.line;
        let reuse = if key.is_empty() {
            None
        } else {
            self.block_of.get(&(key.clone(), mode)).copied()
        };
        let block = match reuse {
            Some(b) => b,
            None => self.new_block(&header, &names, key, &y_cols, &x_cols, comment_at)?,
        };
        self.current = Some(block);
        // Room for the rows up to the next header (one allocation per channel).
        let rows_hint = self.lines[self.pos..]
            .iter()
            .take_while(|l| !is_end_of_header(l))
            .count();
        for &m in &self.blocks[block].members {
            self.channels[m].values.reserve(rows_hint);
        }
        // Samples announced by this header, to notice a truncated file.
        let samples = header
            .tags
            .iter()
            .find(|(t, _)| t == "Samples")
            .and_then(|(_, cells)| {
                y_cols
                    .iter()
                    .filter_map(|&c| cells.get(c).and_then(|v| v.parse::<usize>().ok()))
                    .max()
            });
        self.samples_expected = samples.map(|s| (s, header_line, self.segments));
        self.rows_since_header = 0;
        Ok(())
    }

    pub(super) fn new_block(
        &mut self,
        header: &SegHeader,
        names: &[String],
        key: Vec<String>,
        y_cols: &[usize],
        x_cols: &[Option<usize>],
        comment_at: Option<usize>,
    ) -> Result<usize, LvmError> {
        let mode = self.mode;
        let width = y_cols
            .iter()
            .copied()
            .chain(x_cols.iter().flatten().copied())
            .chain(comment_at)
            .max()
            .map_or(0, |m| m + 1);
        let mut cols = vec![Col::Ignore; width];
        if let Some(c) = comment_at {
            cols[c] = Col::Comment;
        }
        let tag_cell = |tag: &str, col: usize| -> Option<&str> {
            header
                .tags
                .iter()
                .find(|(t, _)| t == tag)
                .and_then(|(_, cells)| cells.get(col))
                .map(String::as_str)
                .filter(|v| !v.is_empty())
        };
        let mut members = Vec::new();
        // In column order: an X channel (One: one shared; Multi: one before each
        // Y channel), then its Y channel.
        let mut x_index_of_col: BTreeMap<usize, usize> = BTreeMap::new();
        for (k, &yc) in y_cols.iter().enumerate() {
            if let Some(xc) = x_cols[k]
                && !x_index_of_col.contains_key(&xc)
            {
                let name = names
                    .get(xc)
                    .filter(|n| !n.is_empty())
                    .cloned()
                    .unwrap_or_else(|| "X_Value".to_string());
                let name = self.unique_name(&name);
                let dim = tag_cell("X_Dimension", yc);
                let unit = (dim == Some("Time")).then(|| "s".to_string());
                let mut ch = new_channel(name, unit, XAxis::None);
                if let Some(d) = dim {
                    ch.properties.insert("X_Dimension".into(), d.to_string());
                }
                let idx = self.channels.len();
                self.channels.push(ch);
                x_index_of_col.insert(xc, idx);
                cols[xc] = Col::Value(idx);
                members.push(idx);
            }
            let name = names
                .get(yc)
                .filter(|n| !n.is_empty())
                .cloned()
                .unwrap_or_else(|| "Untitled".to_string());
            let name = self.unique_name(&name);
            let unit = tag_cell("Y_Unit_Label", yc).map(str::to_string);
            let x = match x_cols[k] {
                Some(xc) => XAxis::Channel(x_index_of_col[&xc]),
                None => match (tag_cell("X0", yc), tag_cell("Delta_X", yc)) {
                    (Some(x0), Some(dx)) => match (self.parse_number(x0), self.parse_number(dx)) {
                        (Some(x0), Some(dx)) => XAxis::Uniform { x0, dx },
                        _ => XAxis::None,
                    },
                    _ => XAxis::None,
                },
            };
            let mut ch = new_channel(name, unit, x);
            for (tag, cells) in &header.tags {
                let per_channel = PER_CHANNEL_TAGS.contains(&tag.as_str());
                let single = cells.iter().skip(2).all(|c| c.is_empty());
                if tag == "Channels" || (!per_channel && single && y_cols.len() > 1) {
                    continue;
                }
                if let Some(v) = cells.get(yc).filter(|v| !v.is_empty()) {
                    ch.properties.insert(tag.clone(), v.clone());
                }
            }
            let idx = self.channels.len();
            self.channels.push(ch);
            cols[yc] = Col::Value(idx);
            members.push(idx);
        }
        // Segment-level entries (Notes, ...): one value for the whole segment.
        for (tag, cells) in &header.tags {
            let per_channel = PER_CHANNEL_TAGS.contains(&tag.as_str());
            let single = cells.iter().skip(2).all(|c| c.is_empty());
            if tag != "Channels" && !per_channel && single && y_cols.len() > 1 {
                let value = cells.get(1).cloned().unwrap_or_default();
                let key = if self.properties.contains_key(tag) {
                    format!("{tag} (segment {})", self.segments)
                } else {
                    tag.clone()
                };
                self.properties.insert(key, value);
            }
        }
        self.block_of.insert((key.clone(), mode), self.blocks.len());
        self.blocks.push(Block {
            key,
            cols,
            members,
            rows: 0,
            comments: BTreeMap::new(),
            ordinal: self.blocks.len(),
            extra_cells_line: None,
        });
        Ok(self.blocks.len() - 1)
    }

    /// LabVIEW's suffixes for a name already taken: `name 1`, `name 2`, ...
    pub(super) fn unique_name(&mut self, name: &str) -> String {
        if self.taken.insert(name.to_string()) {
            return name.to_string();
        }
        let k = self.suffix.entry(name.to_string()).or_insert(0);
        loop {
            *k += 1;
            let candidate = format!("{name} {k}");
            if self.taken.insert(candidate.clone()) {
                return candidate;
            }
        }
    }

    pub(super) fn data_row(&mut self, at: usize) -> Result<(), LvmError> {
        let line = self.lines[at];
        let b = self.current.expect("a block is set before data rows");
        let block = &self.blocks[b];
        let row = block.rows;
        let mut extra = false;
        let mut comment: Option<&str> = None;
        for (j, cell) in self.cells(line).enumerate() {
            let Some(&col) = block.cols.get(j) else {
                if !cell.trim().is_empty() {
                    extra = true;
                }
                continue;
            };
            match col {
                Col::Ignore => {}
                Col::Comment => {
                    let c = cell.trim();
                    if !c.is_empty() {
                        comment = Some(c);
                    }
                }
                Col::Value(idx) => {
                    let c = trim(cell);
                    let v = if c.is_empty() {
                        f64::NAN
                    } else {
                        match self.parse_number(c) {
                            Some(v) => v,
                            None => {
                                return Err(LvmError::NotANumber {
                                    file: self.source.to_string(),
                                    line: at + 1,
                                    column: j + 1,
                                    channel: shorten(&self.channels[idx].name),
                                    value: shorten(c),
                                });
                            }
                        }
                    };
                    let ch = &mut self.channels[idx];
                    // A cell for a channel that already has this row (a repeated
                    // column index cannot happen; guard anyway).
                    if ch.values.len() == row {
                        ch.values.push(v);
                    }
                }
            }
        }
        let block = &mut self.blocks[b];
        for &m in &block.members {
            let ch = &mut self.channels[m];
            if ch.values.len() == row {
                ch.values.push(f64::NAN);
            }
        }
        if let Some(text) = comment {
            let runs = block.comments.entry(text.to_string()).or_default();
            match runs.last_mut() {
                Some(last) if last.1 + 1 == row => last.1 = row,
                _ => runs.push((row, row)),
            }
        }
        if extra && block.extra_cells_line.is_none() {
            block.extra_cells_line = Some(at + 1);
            self.warnings.push(format!(
                "line {}: cells beyond the {} columns of the name row were ignored",
                at + 1,
                block.cols.len()
            ));
        }
        block.rows += 1;
        self.rows_since_header += 1;
        // Short rows are padded with NaN: refuse a file whose padding would dwarf
        // it (a very wide name row over many short rows).
        self.cells_stored += block.members.len();
        if self.cells_stored > self.cells_budget {
            return Err(self.format_err(
                at + 1,
                format!(
                    "{} channels but rows with few cells: more than {} values for a {}-byte file, expected about one cell per channel in each row",
                    self.blocks[b].members.len(),
                    self.cells_budget,
                    self.text_len
                ),
            ));
        }
        Ok(())
    }

    /// Checks the rows read against the segment header's `Samples`.
    pub(super) fn finish_segment(&mut self) {
        if let Some((samples, line, segment)) = self.samples_expected.take()
            && samples > self.rows_since_header
        {
            self.warnings.push(format!(
                "segment {segment} (header at line {line}): Samples says {samples} but {} rows follow; the file looks truncated",
                self.rows_since_header
            ));
        }
        self.rows_since_header = 0;
    }

    /// Each block's Comment column as a label channel, one text per row of the block.
    pub(super) fn comment_labels(&self) -> Vec<crate::log::LabelChannel> {
        let mut out = Vec::new();
        for b in self.blocks.iter().filter(|b| !b.comments.is_empty()) {
            let cells = b.comments.iter().flat_map(|(text, runs)| {
                runs.iter()
                    .flat_map(|&(a, z)| a..=z)
                    .map(move |i| (i, text.as_str()))
            });
            let name = match out.len() {
                0 => "Comment".to_string(),
                n => format!("Comment {n}"),
            };
            out.push(crate::log::LabelChannel {
                name,
                group: None,
                labels: crate::log::Labels::from_cells(b.rows, cells),
                properties: BTreeMap::new(),
            });
        }
        out
    }

    pub(super) fn finish_comments(&mut self) {
        let several = self
            .blocks
            .iter()
            .filter(|b| !b.comments.is_empty())
            .count()
            > 1;
        for b in &self.blocks {
            if b.comments.is_empty() {
                continue;
            }
            let mut text = String::new();
            for (comment, runs) in &b.comments {
                if !text.is_empty() {
                    text.push_str("; ");
                }
                text.push_str(comment);
                text.push_str(": rows ");
                for (i, (a, z)) in runs.iter().enumerate() {
                    if i > 0 {
                        text.push_str(", ");
                    }
                    if a == z {
                        text.push_str(&a.to_string());
                    } else {
                        text.push_str(&format!("{a}-{z}"));
                    }
                }
            }
            let key = if several {
                format!("Comment (block {})", b.ordinal + 1)
            } else {
                "Comment".to_string()
            };
            self.properties.insert(key, text);
        }
    }
}
