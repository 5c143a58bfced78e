//! [`Request::to_argv`](crate::Request::to_argv): a request as the CLI's flags. Only values
//! that differ from the CLI's defaults are written, in the order `aneumesh --help` lists them.

use crate::names::Named;
use crate::request::{ModelRequest, Options};

fn push(a: &mut Vec<String>, flag: &str, v: impl ToString) {
    a.push(format!("--{}", flag.replace('_', "-")));
    a.push(v.to_string());
}

fn push_opt(a: &mut Vec<String>, flag: &str, v: Option<impl ToString>) {
    if let Some(v) = v {
        push(a, flag, v);
    }
}

fn push_flag(a: &mut Vec<String>, flag: &str, on: bool) {
    if on {
        a.push(format!("--{}", flag.replace('_', "-")));
    }
}

pub(crate) fn model(a: &mut Vec<String>, m: &ModelRequest) {
    match m {
        ModelRequest::Idealized(p) => {
            for (k, v) in p.values() {
                push_opt(a, k, v);
            }
            if p.regions != Default::default() {
                push(a, "regions", p.regions.name());
            }
            if let Some(il) = &p.iliacs {
                push_flag(a, "iliacs", true);
                for (k, v) in il.values() {
                    push_opt(a, k, v);
                }
            }
        }
        ModelRequest::Sections(s) => push(a, "config", &s.label),
        ModelRequest::Patient(p) => {
            push(a, "centerline", &p.sources.centerline);
            push(a, "wall_area", &p.sources.wall_area);
            push(a, "lumen_area", &p.sources.lumen_area);
            push(a, "normal", p.normal.name());
            push_opt(a, "wall_thickness", p.wall_thickness);
            push_opt(a, "smooth", p.smooth);
            if p.wall_area_scale != 1.0 {
                push(a, "wall_area_scale", p.wall_area_scale);
            }
            if p.lumen_area_scale != 1.0 {
                push(a, "lumen_area_scale", p.lumen_area_scale);
            }
            push_opt(a, "ilt_angle", p.ilt_angle);
            push_opt(a, "ilt_width", p.ilt_width);
            if p.profile_axis != Default::default() {
                push(a, "profile_axis", p.profile_axis.name());
            }
        }
        ModelRequest::Vmtk(v) => {
            push(a, "centerlines", &v.label);
            if v.radius_array != crate::request::VMTK_RADIUS_ARRAY {
                push(a, "radius_array", &v.radius_array);
            }
            if v.line != 0 {
                push(a, "line", v.line);
            }
            if v.radius_scale != 1.0 {
                push(a, "radius_scale", v.radius_scale);
            }
            push(a, "normal", v.normal.name());
            push_opt(a, "wall_thickness", v.wall_thickness);
        }
        ModelRequest::SimVascular(v) => {
            match &v.project {
                Some(p) => push(a, "project", p),
                None => {
                    push(a, "path", &v.path_label);
                    push(a, "segmentations", &v.segmentations_label);
                }
            }
            if v.units != Default::default() {
                push(a, "units", v.units.name());
            }
            push_opt(a, "wall_thickness", v.wall_thickness);
        }
    }
}

pub(crate) fn options(a: &mut Vec<String>, o: &Options) {
    let d = Options::default();
    if let Some(f) = &o.formats {
        push(a, "formats", f.iter().map(|f| f.name()).collect::<Vec<_>>().join(","));
    }
    push_opt(a, "volume", o.volume.map(|v| v.name()));
    push_opt(a, "volume_regions", o.volume_regions.as_ref());
    if o.wall_layers != d.wall_layers {
        push(a, "wall_layers", o.wall_layers);
    }
    push_opt(a, "ilt_layers", o.ilt_layers);
    push_opt(a, "bl_first_height", o.bl_first_height);
    if o.bl_growth != d.bl_growth {
        push(a, "bl_growth", o.bl_growth);
    }
    if o.bl_count != d.bl_count {
        push(a, "bl_count", o.bl_count);
    }
    push_flag(a, "binary", o.binary);
    push_flag(a, "stl_ascii", o.stl_ascii);
    push_flag(a, "vtp_binary", o.vtp_binary);
    if o.inp_hex_type != d.inp_hex_type {
        push(a, "inp_hex_type", o.inp_hex_type.name());
    }
    if o.edge_length != d.edge_length {
        push(a, "edge_length", o.edge_length);
    }
    push_opt(a, "segments", o.segments);
    push_opt(a, "chord_tol", o.chord_tol);
    for (k, v) in [("extend_inlet", o.extend_inlet), ("extend_outlet", o.extend_outlet)] {
        if v != 0.0 {
            push(a, k, v);
        }
    }
    // Given, 0 included, differs from none in volume runs (see `accuracy::ilt_cutoff`).
    push_opt(a, "ilt_cutoff", o.ilt_cutoff);
    if o.interp != d.interp {
        push(a, "interp", o.interp.name());
    }
    push_flag(a, "preview", o.preview);
    push_opt(a, "preview_title", o.preview_title.as_ref());
    push_opt(a, "threads", o.threads);
}
