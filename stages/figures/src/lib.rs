//! Figures drawn as SVG with one consistent style.
//!
//! Each chart type takes plain data and returns an SVG string; stages decide
//! what to plot, this crate only decides how it looks.

pub mod app_c;
pub mod bias;
pub mod caption;
pub mod catalogue;
pub mod ch1;
pub mod ch2;
pub mod ch3;
pub mod ch4;
pub mod compare;
pub mod errorbar;
pub mod heatmap;
pub mod line;
pub mod markup;
pub mod panels;
pub mod recordings;
pub mod schematic;
pub mod spread;
pub mod style;
pub mod tree;

pub use bias::{QuantityBias, bias_chart};
pub use errorbar::{Arrow, ErrorBarChart, ErrorSeries};
pub use heatmap::Heatmap;
pub use line::{LineChart, RightAxis, Series, SeriesStyle};
pub use schematic::{Arrangement, BlockDiagram, Edge, Node, Shape};
pub use spread::{RowSpread, spread_chart};
pub use tree::{TreeChart, TreeNode};
