//! The file formats of the host: scenarios in JSON or postcard ([`scenario`], with the owning
//! array type [`float_vec`]), the host-only `ensemble` and `geography` members of a JSON
//! scenario ([`ensemble`], [`geography`]), controls files ([`controls_file`]), plan files ([`plan_file`]), the layout
//! of the JSON text written ([`json_text`]), reading and atomic writing ([`io`]), outputs moved into place together ([`staging`]), and the
//! error every parser returns ([`invalid`]).

pub mod controls_file;
pub mod ensemble;
pub mod float_vec;
pub mod geography;
pub mod invalid;
pub mod io;
pub mod json_text;
pub mod plan_file;
pub mod scenario;
pub mod staging;
