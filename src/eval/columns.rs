//! The paper's A–L columns of one frame, or of a window (totals, means).

use serde::Serialize;

/// The paper's A–L columns with TP, FP and FN, for one frame (counts), a total or a mean.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Columns<T> {
    #[serde(rename = "A")]
    pub a: T,
    #[serde(rename = "B")]
    pub b: T,
    #[serde(rename = "C")]
    pub c: T,
    #[serde(rename = "D")]
    pub d: T,
    #[serde(rename = "E")]
    pub e: T,
    #[serde(rename = "F")]
    pub f: T,
    #[serde(rename = "G")]
    pub g: T,
    #[serde(rename = "H")]
    pub h: T,
    #[serde(rename = "I")]
    pub i: T,
    #[serde(rename = "J")]
    pub j: T,
    #[serde(rename = "K")]
    pub k: T,
    #[serde(rename = "L")]
    pub l: T,
    pub tp: T,
    pub fp: T,
    #[serde(rename = "fn")]
    pub fn_: T,
}

impl<T: Copy> Columns<T> {
    /// The values in column order A … L, TP, FP, FN.
    pub fn values(&self) -> [T; 15] {
        [
            self.a, self.b, self.c, self.d, self.e, self.f, self.g, self.h, self.i, self.j, self.k,
            self.l, self.tp, self.fp, self.fn_,
        ]
    }

    pub(super) fn from_values(v: [T; 15]) -> Self {
        Columns {
            a: v[0],
            b: v[1],
            c: v[2],
            d: v[3],
            e: v[4],
            f: v[5],
            g: v[6],
            h: v[7],
            i: v[8],
            j: v[9],
            k: v[10],
            l: v[11],
            tp: v[12],
            fp: v[13],
            fn_: v[14],
        }
    }
}

/// The column names in order.
pub const COLUMN_NAMES: [&str; 15] = [
    "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "TP", "FP", "FN",
];
