//! LabVIEW readers (.lvm, .tdms): the public sample files in tests/data/labview/
//! (see its README.md for their sources and the npTDMS / lvm_read reference
//! values), small hand-made files with values stated here, and a byte-mutation
//! corpus test (truncations and bit flips must give Ok or Err, never a panic).

use loadercal::log::lvm::{LvmError, read_lvm};
use loadercal::log::tdms::{TdmsError, read_tdms};
use loadercal::log::{Channel, Log, XAxis};
use std::path::PathBuf;

fn fixture(name: &str) -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/labview")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn lvm(name: &str) -> Log {
    read_lvm(&fixture(name), name).unwrap_or_else(|e| panic!("{e}"))
}

fn tdms(name: &str) -> Log {
    read_tdms(&fixture(name), name).unwrap_or_else(|e| panic!("{e}"))
}

fn channel<'a>(log: &'a Log, group: Option<&str>, name: &str) -> &'a Channel {
    log.channels
        .iter()
        .find(|c| c.name == name && (group.is_none() || c.group.as_deref() == group))
        .unwrap_or_else(|| {
            let names: Vec<_> = log
                .channels
                .iter()
                .map(|c| format!("{:?}/{}", c.group, c.name))
                .collect();
            panic!("no channel {group:?}/{name} in {}: {names:?}", log.source)
        })
}

fn assert_values(got: &[f64], want: &[f64], tol: f64) {
    assert!(got.len() >= want.len(), "{got:?} shorter than {want:?}");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let ok = (g.is_nan() && w.is_nan()) || (g - w).abs() <= tol;
        assert!(ok, "value {i}: got {g}, expected {w} (tolerance {tol})");
    }
}

fn names(log: &Log) -> Vec<&str> {
    log.channels.iter().map(|c| c.name.as_str()).collect()
}

/// lvm_read's shape: data rows x data columns, where the columns are the X
/// column(s), the Y channels and a Comment column that holds text.
fn lvm_shape(log: &Log) -> (usize, usize) {
    let rows = log
        .channels
        .iter()
        .map(|c| c.values.len())
        .max()
        .unwrap_or(0);
    let comment = usize::from(log.properties.contains_key("Comment"));
    (rows, log.channels.len() + comment)
}

// ---------------------------------------------------------------- LVM samples

#[test]
fn lvm_samples_have_lvm_read_shapes() {
    // README "Reference values": the shapes lvm_read 1.26 gives, rows x columns.
    for (file, shape) in [
        ("short.lvm", (10, 2)),
        ("with_comments.lvm", (9, 5)),
        ("multi_time_column.lvm", (3, 4)),
        ("with_empty_fields.lvm", (7, 8)),
        ("multi_segment_uneven_samples.lvm", (16, 31)),
    ] {
        let log = lvm(file);
        assert_eq!(lvm_shape(&log), shape, "{file}");
        // Every channel of a block has one value per data row (NaN for blanks).
        assert!(
            log.channels.iter().all(|c| c.values.len() == shape.0),
            "{file}"
        );
    }
}

#[test]
fn lvm_short_decimal_comma_and_no_x_column() {
    let log = lvm("short.lvm");
    // The file: X_Columns No, Decimal_Separator ",", X0 0,0000E+0, Delta_X 3,906250E-5.
    assert_eq!(names(&log), ["Excitation (Trigger)", "Response (Trigger)"]);
    let ex = channel(&log, None, "Excitation (Trigger)");
    assert_eq!(ex.unit.as_deref(), Some("Newtons"));
    assert_eq!(
        ex.x,
        XAxis::Uniform {
            x0: 0.0,
            dx: 3.90625e-5
        }
    );
    // First and last data rows: "\t0,914018\t1,204792", "\t0,680572\t1,212775".
    assert_values(&ex.values[..2], &[0.914018, 0.537321], 0.0);
    assert_eq!(ex.values[9], 0.680572);
    let resp = channel(&log, None, "Response (Trigger)");
    assert_eq!(resp.unit.as_deref(), Some("m/s^2"));
    assert_eq!(resp.values[9], 1.212775);
    // Header Date 2013/02/19, Time 09:51:39,1970510124996275989 (cut to ns).
    assert_eq!(
        log.start_time.as_deref(),
        Some("2013-02-19T09:51:39.197051012")
    );
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn lvm_with_comments_windows_1252_irregular_x_and_comment_text() {
    let log = lvm("with_comments.lvm");
    // Bytes 0xE3 and 0xB0 are "ã" and "°" in Windows-1252.
    assert_eq!(
        names(&log),
        [
            "X_Value",
            "Pressão ABS. (MPa)",
            "Temperatura (°C)",
            "Volume (ml)"
        ]
    );
    let p = channel(&log, None, "Pressão ABS. (MPa)");
    assert_eq!(p.unit.as_deref(), Some("MPa"));
    assert_eq!(
        channel(&log, None, "Temperatura (°C)").unit.as_deref(),
        Some("°C")
    );
    // Delta_X says 1, the X column says 0, 0.328878, 1.208397: the X column wins.
    assert_eq!(p.x, XAxis::Channel(0));
    assert_values(&log.channels[0].values, &[0.0, 0.328878, 1.208397], 0.0);
    assert_eq!(log.channels[0].unit.as_deref(), Some("s"));
    assert_values(&p.values, &[1.833787, 1.522167], 0.0);
    // Comment column: row 0 and rows 7-8 "LOST COMMUNICATION", rows 1-6 "OK".
    assert_eq!(
        log.properties.get("Comment").map(String::as_str),
        Some("LOST COMMUNICATION: rows 0, 7-8; OK: rows 1-6")
    );
    // Samples 1 < 9 rows is not a truncation: no warning.
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn lvm_multi_time_column_each_channel_keeps_its_x_and_truncation_warns() {
    let log = lvm("multi_time_column.lvm");
    assert_eq!(
        names(&log),
        ["X_Value", "Voltage", "X_Value 1", "Acceleration"]
    );
    assert_eq!(channel(&log, None, "Voltage").x, XAxis::Channel(0));
    assert_eq!(channel(&log, None, "Acceleration").x, XAxis::Channel(2));
    assert_eq!(
        channel(&log, None, "Acceleration").unit.as_deref(),
        Some("g")
    );
    assert_values(
        &channel(&log, None, "Acceleration").values,
        &[0.532608, 0.502991, 0.467541],
        0.0,
    );
    assert_values(
        &log.channels[2].values,
        &[0.0, 1.953125e-5, 3.90625e-5],
        0.0,
    );
    // Samples 51200 in the header, 3 rows in the file.
    assert_eq!(log.warnings.len(), 1, "{:?}", log.warnings);
    assert!(log.warnings[0].contains("51200"), "{}", log.warnings[0]);
    assert!(log.warnings[0].contains("3 rows"), "{}", log.warnings[0]);
}

#[test]
fn lvm_with_empty_fields_blanks_duplicates_and_notes() {
    let log = lvm("with_empty_fields.lvm");
    assert_eq!(
        names(&log),
        [
            "X_Value",
            "Dev0/Ai0",
            "Dev0/Ai2",
            "Untitled",
            "Untitled 1",
            "Untitled 2",
            "Untitled 3",
            "Dev0/Ai0 1"
        ]
    );
    // Samples 0 channels: every cell empty -> NaN.
    assert!(
        channel(&log, None, "Untitled 2")
            .values
            .iter()
            .all(|v| v.is_nan())
    );
    // Row 7: "0.006000\t-0.020074\t7.254639\t\t\t\t\t-0.020074".
    assert_eq!(channel(&log, None, "Dev0/Ai0 1").values[6], -0.020074);
    assert_eq!(channel(&log, None, "Dev0/Ai2").values[6], 7.254639);
    assert_eq!(
        log.properties.get("Notes").map(String::as_str),
        Some("X values guaranteed valid only for Dev0/Ai0")
    );
    // The file Time (14:37), not the segment Time (15:37), is the start time.
    assert_eq!(
        log.start_time.as_deref(),
        Some("2016-08-11T14:37:48.201000213")
    );
    assert_eq!(
        channel(&log, None, "Dev0/Ai0")
            .properties
            .get("Time")
            .map(String::as_str),
        Some("15:37:48.375")
    );
    // Samples 100, 7 rows.
    assert_eq!(log.warnings.len(), 1, "{:?}", log.warnings);
}

#[test]
fn lvm_multi_segment_uneven_samples_crlf_short_channels() {
    let log = lvm("multi_segment_uneven_samples.lvm");
    assert_eq!(log.channels.len(), 30);
    let x = &log.channels[0];
    assert_eq!(x.name, "X_Value");
    // X column: 0, 0.5, ..., 7.5 (Delta_X 0.5 for the long channels).
    assert_values(&x.values, &[0.0, 0.5, 1.0], 0.0);
    assert_eq!(x.values[15], 7.5);
    // TotalWarmFlow has Samples 1 per segment: a value every 4th row, NaN between.
    let flow = channel(&log, None, "TotalWarmFlow");
    assert_eq!(flow.unit.as_deref(), Some("gpm"));
    assert_values(
        &flow.values[..5],
        &[6.308925, f64::NAN, f64::NAN, f64::NAN, 6.308925],
        0.0,
    );
    assert_eq!(flow.values.iter().filter(|v| !v.is_nan()).count(), 4);
    // CRLF: no "\r" left in the last column's name or the comments.
    assert_eq!(log.channels[29].name, "CDS Flow");
    assert_eq!(
        log.properties.get("Comment").map(String::as_str),
        Some("DummyComment: rows 0, 4, 8, 12")
    );
    assert_eq!(
        log.start_time.as_deref(),
        Some("2023-10-23T15:16:28.319162835")
    );
}

// ------------------------------------------------------------ hand-made LVM

fn lvm_text(text: &str) -> Log {
    read_lvm(text.as_bytes(), "hand.lvm").unwrap_or_else(|e| panic!("{e}"))
}

const HEADER_COMMA: &str = "LabVIEW Measurement\t\nWriter_Version\t2\nReader_Version\t2\n\
Separator\tTab\nDecimal_Separator\t,\nMulti_Headings\tYes\nX_Columns\tOne\n\
Time_Pref\tAbsolute\nDate\t2024/05/06\nTime\t07:08:09,5\n***End_of_Header***\t\n\n";

#[test]
fn lvm_hand_decimal_comma_in_data_and_header() {
    let text = format!(
        "{HEADER_COMMA}Channels\t1\t\nSamples\t3\t\nY_Unit_Label\tbar\t\nX0\t1,5\t\nDelta_X\t0,25\t\n\
         ***End_of_Header***\t\t\nX_Value\tLift Piston\tComment\n1,5\t100,5\n1,75\t-2,25E+1\n2\t\n"
    );
    let log = lvm_text(&text);
    assert_eq!(names(&log), ["X_Value", "Lift Piston"]);
    let p = &log.channels[1];
    assert_eq!(p.unit.as_deref(), Some("bar"));
    // "100,5" = 100.5, "-2,25E+1" = -22.5, an empty cell = NaN.
    assert_values(&p.values, &[100.5, -22.5, f64::NAN], 0.0);
    assert_values(&log.channels[0].values, &[1.5, 1.75, 2.0], 0.0);
    // X0 "1,5" is kept as text in the channel's properties.
    assert_eq!(p.properties.get("X0").map(String::as_str), Some("1,5"));
    assert_eq!(log.start_time.as_deref(), Some("2024-05-06T07:08:09.5"));
}

#[test]
fn lvm_hand_x_columns_no_gives_uniform_axis() {
    let text = HEADER_COMMA.replace("X_Columns\tOne", "X_Columns\tNo")
        + "Channels\t2\t\t\nSamples\t2\t2\t\nX0\t0,0\t2,0\t\nDelta_X\t0,05\t0,1\t\n\
           ***End_of_Header***\t\t\t\nX_Value\ta\tb\tComment\n\t1\t2\n\t3\t4\n";
    let log = lvm_text(&text);
    assert_eq!(names(&log), ["a", "b"]);
    assert_eq!(log.channels[0].x, XAxis::Uniform { x0: 0.0, dx: 0.05 });
    assert_eq!(log.channels[1].x, XAxis::Uniform { x0: 2.0, dx: 0.1 });
    assert_values(&log.channels[1].values, &[2.0, 4.0], 0.0);
}

#[test]
fn lvm_hand_multi_x_columns() {
    // Two channels, each after its own X column; header cells under the Y columns.
    let text = "LabVIEW Measurement\t\nSeparator\tTab\nDecimal_Separator\t.\nX_Columns\tMulti\n\
                ***End_of_Header***\t\n\nChannels\t2\t\t\t\nY_Unit_Label\tV\t\tmA\t\n\
                X_Dimension\tTime\t\tTime\t\n***End_of_Header***\t\t\t\t\n\
                X_Value\tboom\tX_Value\tbell\tComment\n0\t1.5\t0.1\t-1\n0.05\t1.6\t0.2\t-2\n";
    let log = lvm_text(text);
    assert_eq!(names(&log), ["X_Value", "boom", "X_Value 1", "bell"]);
    assert_eq!(log.channels[1].x, XAxis::Channel(0));
    assert_eq!(log.channels[3].x, XAxis::Channel(2));
    assert_eq!(log.channels[3].unit.as_deref(), Some("mA"));
    assert_values(&log.channels[2].values, &[0.1, 0.2], 0.0);
    assert_values(&log.channels[3].values, &[-1.0, -2.0], 0.0);
    assert_eq!(log.channels[2].unit.as_deref(), Some("s"));
}

#[test]
fn lvm_hand_without_header() {
    // A name row, then data: columns become channels without an X axis.
    let log = lvm_text("Time\tLift Piston [bar]\n0\t10\n0.05\t11\n");
    assert_eq!(names(&log), ["Time", "Lift Piston [bar]"]);
    assert_eq!(log.channels[0].x, XAxis::None);
    assert_values(&log.channels[1].values, &[10.0, 11.0], 0.0);
    // Only numbers, decimal comma, CRLF: LabVIEW's default names.
    let log = lvm_text("0,5\t1,25\r\n1,5\t2,25\r\n");
    assert_eq!(names(&log), ["Untitled", "Untitled 1"]);
    assert_values(&log.channels[1].values, &[1.25, 2.25], 0.0);
    // An X_Value name row: the first column is the X channel.
    let log = lvm_text("X_Value\tA\tA\n0\t1\t2\n");
    assert_eq!(names(&log), ["X_Value", "A", "A 1"]);
    assert_eq!(log.channels[2].x, XAxis::Channel(0));
}

#[test]
fn lvm_hand_comma_separator_and_segments() {
    // Separator Comma; two segments with the same names are concatenated, a third
    // with other names adds channels (its X column becomes "X_Value 1").
    let head = "LabVIEW Measurement,\nSeparator,Comma\nDecimal_Separator,.\nMulti_Headings,Yes\n\
                X_Columns,One\n***End_of_Header***,\n\n";
    let seg = |names: &str, rows: &str| {
        format!("Channels,1,\nSamples,2,\n***End_of_Header***,,\nX_Value,{names},Comment\n{rows}\n")
    };
    let text = format!(
        "{head}{}{}{}",
        seg("p", "0,1\n0.1,2"),
        seg("p", "0.2,3\n0.3,4"),
        seg("q", "0,9\n1,8")
    );
    let log = lvm_text(&text);
    assert_eq!(names(&log), ["X_Value", "p", "X_Value 1", "q"]);
    assert_values(&log.channels[1].values, &[1.0, 2.0, 3.0, 4.0], 0.0);
    assert_values(&log.channels[0].values, &[0.0, 0.1, 0.2, 0.3], 0.0);
    assert_eq!(log.channels[3].x, XAxis::Channel(2));
    assert_values(&log.channels[3].values, &[9.0, 8.0], 0.0);
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn lvm_hand_data_without_segment_header_then_a_segment() {
    // A name row and data straight after the file header, then a full segment
    // with other names: the first rows are data, not part of the later header.
    let text = "LabVIEW Measurement\t\nX_Columns\tOne\n***End_of_Header***\t\n\n\
                X_Value\ta\n0\t1\n1\t2\n\nChannels\t1\t\nY_Unit_Label\tbar\t\n\
                ***End_of_Header***\t\t\nX_Value\tb\n0\t5\n";
    let log = lvm_text(text);
    assert_eq!(names(&log), ["X_Value", "a", "X_Value 1", "b"]);
    assert_values(&log.channels[1].values, &[1.0, 2.0], 0.0);
    assert_eq!(log.channels[3].unit.as_deref(), Some("bar"));
    assert_values(&log.channels[3].values, &[5.0], 0.0);
}

#[test]
fn lvm_hand_one_header_many_blocks() {
    // Multi_Headings No: data blocks after one header (blank-line separated) append.
    let text = "LabVIEW Measurement\t\nMulti_Headings\tNo\nX_Columns\tOne\n***End_of_Header***\t\n\n\
                Channels\t1\t\nSamples\t2\t\n***End_of_Header***\t\t\nX_Value\tv\tComment\n\
                0\t1\n1\t2\n\n2\t3\n3\t4\tlast\n";
    let log = lvm_text(text);
    assert_values(&log.channels[1].values, &[1.0, 2.0, 3.0, 4.0], 0.0);
    assert_eq!(
        log.properties.get("Comment").map(String::as_str),
        Some("last: rows 3")
    );
}

#[test]
fn lvm_hand_windows_1252_names() {
    let mut bytes = b"Temp (".to_vec();
    bytes.push(0xB0); // degree sign in Windows-1252
    bytes.extend_from_slice(b"C)\tDruck\n20\t1\n");
    let log = read_lvm(&bytes, "w.lvm").unwrap();
    assert_eq!(names(&log), ["Temp (°C)", "Druck"]);
}

#[test]
fn lvm_errors_name_file_line_column_and_value() {
    let err = read_lvm(b"X_Value\tp\n0\t1\n0.1\tn/a\n", "run3.lvm").unwrap_err();
    assert_eq!(
        err.to_string(),
        "run3.lvm: line 3, column 2 (channel \"p\"): expected a number, found \"n/a\""
    );
    assert!(matches!(
        read_lvm(b" \n\n", "e.lvm"),
        Err(LvmError::Empty { .. })
    ));
    let err = read_lvm(
        b"LabVIEW Measurement\t\nX_Columns\tTwo\n***End_of_Header***\n",
        "x.lvm",
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "x.lvm: line 2: X_Columns is \"Two\", expected No, One or Multi"
    );
    let err = read_lvm(b"LabVIEW Measurement\t\nSeparator\tTab\n", "h.lvm").unwrap_err();
    assert!(
        err.to_string().contains("no \"***End_of_Header***\""),
        "{err}"
    );
}

// -------------------------------------------------------------- TDMS samples

#[test]
fn tdms_samples_match_nptdms() {
    // README "Reference values" (npTDMS 1.13.0).
    let log = tdms("Digital_Input.tdms");
    let c = channel(
        &log,
        Some("07/09/2012 06:58:23 PM - Digital Input - All Data"),
        "Dev1_port3_line7 - line 0",
    );
    assert_eq!(c.values.len(), 20000);
    assert_values(&c.values, &[0.0, 1.0, 0.0, 1.0], 0.0);
    // wf_increment 0.0005 s (README).
    assert_eq!(
        c.x,
        XAxis::Uniform {
            x0: 0.0,
            dx: 0.0005
        }
    );

    let log = tdms("raw1.tdms");
    let c = channel(&log, Some("Layer Data"), "First  Channel");
    assert_eq!(c.values.len(), 2000);
    assert_values(
        &c.values,
        &[-0.18402661, 0.14801477, -0.24506363, -0.29725028],
        1e-8,
    );
    assert_eq!(c.unit.as_deref(), Some("Volts"));
    assert_eq!(log.channels.len(), 7);
    assert!(log.channels.iter().all(|c| c.values.len() == 2000));

    let log = tdms("big_endian.tdms");
    let c = channel(&log, Some("Measured Data"), "Phase sweep");
    assert_eq!(c.values.len(), 3500);
    assert_values(&c.values, &[0.0, 0.0634176, 0.1265799, 0.1892325], 1e-7);
    assert_eq!(log.channels.len(), 2);

    let log = tdms("good_tdms_1.tdms");
    let c = channel(&log, Some("acceleration"), "TP_ACC_LAT19_315deg_X");
    assert_eq!(c.values.len(), 18000);
    assert_values(&c.values, &[0.00521885, 0.00529846, 0.00477579], 1e-8);
    assert_eq!(c.unit.as_deref(), Some("g"));
    // 30 Hz (README): wf_increment 1/30 s.
    match c.x {
        XAxis::Uniform { x0, dx } => {
            assert_eq!(x0, 0.0);
            assert!((dx - 1.0 / 30.0).abs() < 1e-12, "{dx}");
        }
        ref other => panic!("{other:?}"),
    }
    assert_eq!(log.channels.len(), 8);
    assert_eq!(
        log.properties.get("Author").map(String::as_str),
        Some("BB-C01-DAQ")
    );
    assert!(
        log.start_time
            .as_deref()
            .is_some_and(|t| t.starts_with("2020-04-09T22:00:00"))
    );

    let log = tdms("IncrementalMetaInformationInterleavedData.tdms");
    let c = channel(&log, Some("Time Domain"), "Time");
    assert_values(&c.values, &[124300.04, 124301.0], 1e-9);
    assert_eq!(c.values.len(), 2);
    // 11 DBL channels with 2 values each (README).
    assert_eq!(log.channels.len(), 11);
    assert!(log.channels.iter().all(|c| c.values.len() == 2));
    assert!(log.channels.iter().any(|c| c.name == "Mod2/ai0"));
}

#[test]
fn tdms_samples_read_without_warnings() {
    for f in [
        "Digital_Input.tdms",
        "raw1.tdms",
        "big_endian.tdms",
        "good_tdms_1.tdms",
        "IncrementalMetaInformationInterleavedData.tdms",
    ] {
        let log = tdms(f);
        assert!(log.warnings.is_empty(), "{f}: {:?}", log.warnings);
    }
}

// ------------------------------------------------------------ hand-made TDMS

const META: u32 = 1 << 1;
const NEW_LIST: u32 = 1 << 2;
const RAW: u32 = 1 << 3;
const INTERLEAVED: u32 = 1 << 5;
const BIG_ENDIAN: u32 = 1 << 6;
const DAQMX: u32 = 1 << 7;

/// A byte writer in one byte order, for TDMS metadata and data.
struct W {
    be: bool,
    buf: Vec<u8>,
}

impl W {
    fn new(be: bool) -> Self {
        W {
            be,
            buf: Vec::new(),
        }
    }
    fn u32(&mut self, v: u32) -> &mut Self {
        let b = if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn u64(&mut self, v: u64) -> &mut Self {
        let b = if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn i16(&mut self, v: i16) -> &mut Self {
        let b = if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn f32(&mut self, v: f32) -> &mut Self {
        let b = if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn f64(&mut self, v: f64) -> &mut Self {
        let b = if self.be {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        };
        self.buf.extend_from_slice(&b);
        self
    }
    fn str(&mut self, s: &str) -> &mut Self {
        self.u32(s.len() as u32);
        self.buf.extend_from_slice(s.as_bytes());
        self
    }
    /// One value of TDMS type `code` (i8..u64, f32, f64, bool).
    fn val(&mut self, code: u32, x: f64) -> &mut Self {
        let be = self.be;
        macro_rules! put {
            ($v:expr) => {{
                let v = $v;
                let b = if be { v.to_be_bytes() } else { v.to_le_bytes() };
                self.buf.extend_from_slice(&b);
            }};
        }
        match code {
            1 => put!(x as i8),
            2 => put!(x as i16),
            3 => put!(x as i32),
            4 => put!(x as i64),
            5 => put!(x as u8),
            6 => put!(x as u16),
            7 => put!(x as u32),
            8 => put!(x as u64),
            9 => put!(x as f32),
            10 => put!(x),
            0x21 => self.buf.push(x as u8),
            _ => panic!("no writer for type {code}"),
        }
        self
    }
    /// A plain raw-data index: type code, dimension 1, n values.
    fn index(&mut self, ty: u32, n: u64) -> &mut Self {
        self.u32(20).u32(ty).u32(1).u64(n)
    }
    fn prop_f64(&mut self, name: &str, v: f64) -> &mut Self {
        self.str(name).u32(10).f64(v)
    }
    fn prop_str(&mut self, name: &str, v: &str) -> &mut Self {
        self.str(name).u32(0x20).str(v)
    }
    fn prop_i32(&mut self, name: &str, v: i32) -> &mut Self {
        self.str(name).u32(3).u32(v as u32)
    }
    /// A timestamp (seconds since 1904-01-01 UTC, fraction / 2^64).
    fn time(&mut self, secs: i64, frac: u64) -> &mut Self {
        if self.be {
            self.u64(secs as u64).u64(frac)
        } else {
            self.u64(frac).u64(secs as u64)
        }
    }
}

/// A segment: lead-in (ToC little-endian, the rest in the segment's order),
/// metadata and raw data. `incomplete`: next-segment offset all ones.
fn segment(toc: u32, meta: &[u8], raw: &[u8], incomplete: bool) -> Vec<u8> {
    let be = toc & BIG_ENDIAN != 0;
    let mut out = b"TDSm".to_vec();
    out.extend_from_slice(&toc.to_le_bytes());
    let mut lead = W::new(be);
    let next = if incomplete {
        u64::MAX
    } else {
        (meta.len() + raw.len()) as u64
    };
    lead.u32(4713).u64(next).u64(meta.len() as u64);
    out.extend_from_slice(&lead.buf);
    out.extend_from_slice(meta);
    out.extend_from_slice(raw);
    out
}

#[test]
fn tdms_hand_big_endian_interleaved_two_channels() {
    // Two channels interleaved, big-endian: i16 "p" [1, -2, 3] and f64 "q" [0.5, 1.5, 2.5].
    let mut m = W::new(true);
    m.u32(4);
    m.str("/")
        .u32(0xFFFF_FFFF)
        .u32(1)
        .prop_str("Author", "hand");
    m.str("/'G/1'")
        .u32(0xFFFF_FFFF)
        .u32(1)
        .prop_str("site", "lab");
    m.str("/'G/1'/'p'").index(2, 3).u32(2);
    m.prop_str("unit_string", "bar")
        .prop_f64("wf_increment", 0.05);
    m.str("/'G/1'/'q'")
        .index(10, 3)
        .u32(1)
        .prop_f64("wf_start_offset", 2.0);
    let mut d = W::new(true);
    for (p, q) in [(1, 0.5), (-2, 1.5), (3, 2.5)] {
        d.i16(p).f64(q);
    }
    let file = segment(
        META | NEW_LIST | RAW | INTERLEAVED | BIG_ENDIAN,
        &m.buf,
        &d.buf,
        false,
    );
    let log = read_tdms(&file, "hand.tdms").unwrap();
    assert_eq!(names(&log), ["p", "q"]);
    let p = channel(&log, Some("G/1"), "p");
    assert_values(&p.values, &[1.0, -2.0, 3.0], 0.0);
    assert_eq!(p.unit.as_deref(), Some("bar"));
    assert_eq!(p.x, XAxis::Uniform { x0: 0.0, dx: 0.05 });
    let q = channel(&log, Some("G/1"), "q");
    assert_values(&q.values, &[0.5, 1.5, 2.5], 0.0);
    // wf_start_offset without wf_increment is no axis, but kept as a property.
    assert_eq!(q.x, XAxis::None);
    assert_eq!(
        q.properties.get("wf_start_offset").map(String::as_str),
        Some("2")
    );
    assert_eq!(
        log.properties.get("Author").map(String::as_str),
        Some("hand")
    );
    assert_eq!(
        log.properties.get("[G/1] site").map(String::as_str),
        Some("lab")
    );
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn tdms_hand_every_numeric_type_in_both_byte_orders() {
    // (tdsDataType code, channel, two values at the ends of the type's range
    // or with exact binary fractions, so f64 holds them exactly).
    let chans: [(u32, &str, [f64; 2]); 11] = [
        (1, "i8", [-128.0, 127.0]),
        (2, "i16", [-32768.0, 300.0]),
        (3, "i32", [-2_147_483_648.0, 70_000.0]),
        (4, "i64", [-5e12, 5e12]),
        (5, "u8", [0.0, 255.0]),
        (6, "u16", [65535.0, 1.0]),
        (7, "u32", [4_294_967_295.0, 2.0]),
        (8, "u64", [1e15, 3.0]),
        (9, "f32", [0.5, -0.25]),
        (10, "f64", [1e-3, -2.5]),
        (0x21, "bool", [1.0, 0.0]),
    ];
    for be in [false, true] {
        let mut m = W::new(be);
        m.u32(chans.len() as u32);
        for (code, name, _) in chans {
            m.str(&format!("/'t'/'{name}'")).index(code, 2).u32(0);
        }
        let mut d = W::new(be);
        for (code, _, values) in chans {
            for x in values {
                d.val(code, x);
            }
        }
        let toc = META | NEW_LIST | RAW | if be { BIG_ENDIAN } else { 0 };
        let log = read_tdms(&segment(toc, &m.buf, &d.buf, false), "types.tdms").unwrap();
        for (_, name, values) in chans {
            assert_eq!(
                channel(&log, Some("t"), name).values,
                values,
                "{name}, big endian {be}"
            );
        }
    }
}

#[test]
fn tdms_hand_incremental_metadata_and_chunks() {
    // Segment 0: new list, "a" u8 x2 and "b" f32 x2 per chunk, two chunks (20 bytes):
    //   a = 1, 2 | b = 0.5, 1.5 | a = 3, 4 | b = 2.5, 3.5
    let mut m = W::new(false);
    m.u32(2);
    m.str("/'g'/'a'").index(5, 2).u32(0);
    m.str("/'g'/'b'").index(9, 2).u32(0);
    let mut d = W::new(false);
    d.buf.extend_from_slice(&[1, 2]);
    d.f32(0.5).f32(1.5);
    d.buf.extend_from_slice(&[3, 4]);
    d.f32(2.5).f32(3.5);
    let mut file = segment(META | NEW_LIST | RAW, &m.buf, &d.buf, false);
    // Segment 1: metadata without a new list: "b" has no data now (0xFFFFFFFF),
    // "a" carries over from the list: a = 5, 6.
    let mut m = W::new(false);
    m.u32(1);
    m.str("/'g'/'b'").u32(0xFFFF_FFFF).u32(0);
    file.extend(segment(META | RAW, &m.buf, &[5, 6], false));
    // Segment 2: no metadata at all: the same list again, a = 7, 8.
    file.extend(segment(RAW, &[], &[7, 8], false));
    // Segment 3: a new list with only "b", index 0 = same as before: b = 4.5, 5.5.
    let mut m = W::new(false);
    m.u32(1);
    m.str("/'g'/'b'").u32(0).u32(1).prop_str("unit_string", "V");
    let mut d = W::new(false);
    d.f32(4.5).f32(5.5);
    file.extend(segment(META | NEW_LIST | RAW, &m.buf, &d.buf, false));
    let log = read_tdms(&file, "inc.tdms").unwrap();
    let a = channel(&log, Some("g"), "a");
    assert_values(&a.values, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], 0.0);
    assert_eq!(a.values.len(), 8);
    let b = channel(&log, Some("g"), "b");
    assert_values(&b.values, &[0.5, 1.5, 2.5, 3.5, 4.5, 5.5], 0.0);
    assert_eq!(b.values.len(), 6);
    assert_eq!(b.unit.as_deref(), Some("V"));
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn tdms_hand_incomplete_last_segment_reads_to_the_end() {
    // One f64 channel, 4 values per chunk; the last segment has no size and holds
    // 6 values: one whole chunk and half of the next.
    let mut m = W::new(false);
    m.u32(1);
    m.str("/'g'/'x'").index(10, 4).u32(0);
    let mut d = W::new(false);
    for v in [1.0, 2.0, 3.0, 4.0, 5.0, 6.0] {
        d.f64(v);
    }
    let file = segment(META | NEW_LIST | RAW, &m.buf, &d.buf, true);
    let log = read_tdms(&file, "crash.tdms").unwrap();
    assert_values(
        &log.channels[0].values,
        &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        0.0,
    );
    assert_eq!(log.channels[0].values.len(), 6);
    assert!(
        log.warnings
            .iter()
            .any(|w| w.contains("read to the end of the file")),
        "{:?}",
        log.warnings
    );
    // The same file cut inside the raw data (its stated size runs past the end):
    // whole values only, with a warning.
    let cut = &file[..file.len() - 4];
    let log = read_tdms(cut, "cut.tdms").unwrap();
    assert_eq!(log.channels[0].values.len(), 5);
}

#[test]
fn tdms_hand_daqmx_format_changing_and_digital_line_scalers() {
    // DAQmx raw data, one raw buffer of 3-byte records: i16 at byte 0 (channel
    // "ai0", DAQmx type 3 = i16, scaled by NI_Scale[1]: 0.5 * raw + 1) and a
    // digital byte at byte 2 whose bit 3 is channel "line3" (u8, digital-line scaler).
    let mut m = W::new(false);
    m.u32(2);
    m.str("/'dev'/'ai0'")
        .u32(0x1269)
        .u32(0xFFFF_FFFF)
        .u32(1)
        .u64(3);
    m.u32(1).u32(3).u32(0).u32(0).u32(0).u32(0); // scaler: i16, buffer 0, byte 0, bitmap, id 0
    m.u32(1).u32(3); // one raw buffer, 3 bytes wide
    m.u32(5);
    m.prop_str("NI_Scaling_Status", "unscaled");
    m.prop_str("NI_Scale[1]_Scale_Type", "Linear");
    m.prop_f64("NI_Scale[1]_Linear_Slope", 0.5);
    m.prop_f64("NI_Scale[1]_Linear_Y_Intercept", 1.0);
    m.prop_i32("NI_Scale[1]_Linear_Input_Source", 0);
    m.str("/'dev'/'line3'").u32(0x126A).u32(5).u32(1).u64(3);
    m.u32(1).u32(0).u32(0).u32(2 * 8 + 3); // scaler: u8, buffer 0, bit 19 = byte 2, bit 3
    m.buf.push(0); // sample format bitmap (one byte for digital lines)
    m.u32(0); // scale id
    m.u32(1).u32(3);
    m.u32(0);
    let mut d = W::new(false);
    for (raw, byte) in [(10i16, 0b1000u8), (-4, 0b0111), (0, 0xFF)] {
        d.i16(raw);
        d.buf.push(byte);
    }
    let file = segment(META | NEW_LIST | RAW | DAQMX, &m.buf, &d.buf, false);
    let log = read_tdms(&file, "daqmx.tdms").unwrap();
    // 0.5 * [10, -4, 0] + 1 = [6, -1, 1]; bit 3 of [0b1000, 0b0111, 0xFF] = [1, 0, 1].
    assert_values(&channel(&log, None, "ai0").values, &[6.0, -1.0, 1.0], 0.0);
    assert_values(&channel(&log, None, "line3").values, &[1.0, 0.0, 1.0], 0.0);
    assert!(log.warnings.is_empty(), "{:?}", log.warnings);
}

#[test]
fn tdms_hand_timestamps_and_start_time() {
    // A timestamp channel and wf_start_time; 2082844800 s after 1904 is 1970-01-01.
    let unix0 = 2_082_844_800i64;
    let mut m = W::new(false);
    m.u32(2);
    m.str("/'g'/'t'").index(0x44, 3).u32(0);
    m.str("/'g'/'v'").index(3, 3).u32(2);
    m.str("wf_start_time")
        .u32(0x44)
        .time(unix0 + 86_400, 1 << 63);
    m.prop_f64("wf_increment", 0.5);
    let mut d = W::new(false);
    d.time(unix0, 0).time(unix0, 1 << 62).time(unix0 + 2, 0);
    for v in [7u32, 8, 9] {
        d.u32(v);
    }
    let file = segment(META | NEW_LIST | RAW, &m.buf, &d.buf, false);
    let log = read_tdms(&file, "t.tdms").unwrap();
    let t = channel(&log, None, "t");
    // Seconds since the first timestamp: 0, 2^62 / 2^64 = 0.25, 2.
    assert_values(&t.values, &[0.0, 0.25, 2.0], 0.0);
    assert_eq!(
        t.properties.get("t0").map(String::as_str),
        Some("1970-01-01T00:00:00Z")
    );
    assert_eq!(log.start_time.as_deref(), Some("1970-01-02T00:00:00.5Z"));
    assert_values(&channel(&log, None, "v").values, &[7.0, 8.0, 9.0], 0.0);
}

#[test]
fn tdms_hand_linear_scaling_of_plain_data_and_string_channel_left_out() {
    let mut m = W::new(false);
    m.u32(2);
    m.str("/'g'/'raw'").index(3, 2).u32(3);
    m.prop_str("NI_Scale[0]_Scale_Type", "Linear");
    m.prop_f64("NI_Scale[0]_Linear_Slope", 2.0);
    m.prop_f64("NI_Scale[0]_Linear_Y_Intercept", -1.0);
    // A string channel: index with its total byte size.
    m.str("/'g'/'notes'")
        .u32(28)
        .u32(0x20)
        .u32(1)
        .u64(2)
        .u64(8 + 3)
        .u32(0);
    let mut d = W::new(false);
    d.u32(5).u32(6);
    d.u32(1).u32(3);
    d.buf.extend_from_slice(b"abc");
    let file = segment(META | NEW_LIST | RAW, &m.buf, &d.buf, false);
    let log = read_tdms(&file, "s.tdms").unwrap();
    // 2 * [5, 6] - 1 = [9, 11]; the string channel is not a numeric channel.
    assert_eq!(names(&log), ["raw"]);
    assert_values(&log.channels[0].values, &[9.0, 11.0], 0.0);
    assert!(
        log.warnings.iter().any(|w| w.contains("notes")),
        "{:?}",
        log.warnings
    );
}

#[test]
fn tdms_errors_name_file_segment_and_byte() {
    // A zip (xlsx) file given as TDMS: its first bytes are "PK" 03 04.
    assert_eq!(
        read_tdms(b"PK\x03\x04rest", "a.tdms")
            .unwrap_err()
            .to_string(),
        "a.tdms: not a TDMS file: expected the tag \"TDSm\" at byte 0, found the bytes 50 4B 03 04"
    );
    assert_eq!(
        read_tdms(b"", "e.tdms").unwrap_err().to_string(),
        "e.tdms: not a TDMS file: expected the tag \"TDSm\" at byte 0, found an empty file"
    );
    // Raw-data index 0 for an object never seen before.
    let mut m = W::new(false);
    m.u32(1);
    m.str("/'g'/'a'").u32(0).u32(0);
    let file = segment(META | NEW_LIST | RAW, &m.buf, &[], false);
    let err = read_tdms(&file, "z.tdms").unwrap_err();
    assert!(
        matches!(err, TdmsError::Segment { segment: 0, .. }),
        "{err}"
    );
    assert_eq!(
        err.to_string(),
        "z.tdms: segment 0 (lead-in at byte 0), byte 44: object /'g'/'a' says its raw data index is the same as before (0), but it has none before"
    );
    // An unknown data type.
    let mut m = W::new(false);
    m.u32(1);
    m.str("/'g'/'a'").index(0x99, 1).u32(0);
    let err = read_tdms(&segment(META | RAW, &m.buf, &[0; 8], false), "u.tdms").unwrap_err();
    assert!(
        err.to_string().contains("unknown data type 0x00000099"),
        "{err}"
    );
}

// ------------------------------------------- round trip (property, proptest)

/// The numeric tdsDataType codes, for the round trip below.
const NUMERIC_CODES: [u32; 11] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 0x21];

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(64))]

    /// Channels written by the test's own writer (any numeric types, either byte
    /// order, interleaved or contiguous, several chunks, a second segment that
    /// reuses the metadata) read back to exactly the values written.
    #[test]
    fn tdms_round_trip(
        be in proptest::bool::ANY,
        interleaved in proptest::bool::ANY,
        chunks in 1usize..4,
        n in 0usize..6,
        types in proptest::collection::vec(0usize..NUMERIC_CODES.len(), 1..5),
        seed in 0u64..1000,
    ) {
        // Value k of channel c: a small whole number, exact in every type,
        // negative half the time for the signed and float types.
        let value = |c: usize, k: usize, code: u32| {
            let v = ((k as u64 * 37 + c as u64 * 11 + seed) % 100) as i64;
            match code {
                0x21 => (v % 2) as f64,
                5..=8 => v as f64,
                _ => (v - 50) as f64,
            }
        };
        let codes: Vec<u32> = types.iter().map(|&t| NUMERIC_CODES[t]).collect();
        let mut m = W::new(be);
        m.u32(codes.len() as u32);
        for (c, &code) in codes.iter().enumerate() {
            m.str(&format!("/'g'/'c{c}'")).index(code, n as u64).u32(0);
        }
        let mut expected: Vec<Vec<f64>> = vec![Vec::new(); codes.len()];
        let mut k = 0;
        let mut data = || {
            let mut d = W::new(be);
            for _ in 0..chunks {
                if interleaved {
                    for i in 0..n {
                        for (c, &code) in codes.iter().enumerate() {
                            let v = value(c, k + i, code);
                            d.val(code, v);
                            expected[c].push(v);
                        }
                    }
                } else {
                    for (c, &code) in codes.iter().enumerate() {
                        for i in 0..n {
                            let v = value(c, k + i, code);
                            d.val(code, v);
                            expected[c].push(v);
                        }
                    }
                }
                k += n;
            }
            d.buf
        };
        let order = if be { BIG_ENDIAN } else { 0 } | if interleaved { INTERLEAVED } else { 0 };
        let first = data();
        let second = data();
        let mut file = segment(META | NEW_LIST | RAW | order, &m.buf, &first, false);
        file.extend(segment(RAW | order, &[], &second, false));
        let log = read_tdms(&file, "round.tdms").unwrap();
        for (c, want) in expected.iter().enumerate() {
            let got = &channel(&log, Some("g"), &format!("c{c}")).values;
            proptest::prop_assert_eq!(got, want, "channel c{} of type {}", c, codes[c]);
        }
        proptest::prop_assert!(log.warnings.is_empty(), "{:?}", log.warnings);
    }
}

// ---------------------------------------------------- robustness (mutations)

/// A small deterministic generator (xorshift64*), so failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// Truncations and bit flips of every sample (and of the CSV/TSV/TXT logs of
/// `tests/data/logs` and `tests/data/validate`) must give Ok or Err, never a panic;
/// each file's run happens on a thread, and all must finish within two minutes
/// (no hang).
#[test]
fn mutated_samples_never_panic_or_hang() {
    let files = [
        "short.lvm",
        "with_comments.lvm",
        "multi_time_column.lvm",
        "with_empty_fields.lvm",
        "multi_segment_uneven_samples.lvm",
        "Digital_Input.tdms",
        "raw1.tdms",
        "big_endian.tdms",
        "IncrementalMetaInformationInterleavedData.tdms",
        "good_tdms_1.tdms",
        "../logs/good.csv",
        "../logs/flags.csv",
        "../logs/roles.tsv",
        "../logs/noheader.txt",
        "../validate/two_windows.csv",
    ];
    // One thread per file, all at once; each must report back before the deadline.
    let mut waiting = Vec::new();
    for (k, file) in files.iter().enumerate() {
        let bytes = fixture(file);
        let (tx, rx) = std::sync::mpsc::channel();
        let name = file.to_string();
        std::thread::spawn(move || {
            let read = |b: &[u8]| {
                if name.ends_with(".lvm") {
                    let _ = read_lvm(b, &name);
                } else if name.ends_with(".tdms") {
                    let _ = read_tdms(b, &name);
                } else if let Ok(log) = loadercal::log::csv::read(b, &name, &Default::default()) {
                    // Every column of a table is as long as the table.
                    let n = log.channels.first().map_or(0, |c| c.values.len());
                    assert!(log.channels.iter().all(|c| c.values.len() == n), "{name}");
                }
            };
            let mut rng = Rng(0x9E37_79B9_7F4A_7C15 ^ (k as u64 + 1));
            // Large files get fewer tries to keep the debug-build test quick.
            let tries = if bytes.len() > 100_000 { 12 } else { 100 };
            for _ in 0..tries {
                let cut = rng.below(bytes.len() + 1);
                read(&bytes[..cut]);
                let mut m = bytes.clone();
                for _ in 0..1 + rng.below(8) {
                    let i = rng.below(m.len());
                    m[i] ^= 1 << rng.below(8);
                }
                read(&m);
                // A changed byte in the first kilobyte hits the metadata.
                let mut m = bytes.clone();
                let i = rng.below(m.len().min(1024));
                m[i] = rng.next() as u8;
                read(&m);
            }
            tx.send(()).ok();
        });
        waiting.push((file, rx));
    }
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    for (file, rx) in waiting {
        let left = deadline.saturating_duration_since(std::time::Instant::now());
        match rx.recv_timeout(left) {
            Ok(()) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {
                panic!("{file}: the mutated reads took over two minutes (a hang?)")
            }
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                panic!("{file}: a mutated read panicked (see the thread's message above)")
            }
        }
    }
}
