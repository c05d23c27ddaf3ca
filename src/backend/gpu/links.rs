//! The host side of the `links` kernel (shaders/links.wgsl): path loss and sector gain of
//! arbitrary links in f32, so that the shader twins of `propagation` and `antenna` are
//! tested against the f64 originals.

use glam::DVec3;

use super::device::Context;
use super::shaders::{
    ACCESS_36777, ACCESS_A2G, LINK_ACCESS, LINK_BACKHAUL, LINK_GROUND, PROFILE_38901, PROFILE_PAPER,
};
use super::types::{GpuLinkQuery, GpuLinkResult, LinkParams};
use crate::antenna::Sector;
use crate::error::{Error, Result};
use crate::propagation::{LinkKind, LinkLoss};
use crate::scenario::{Profile, Scenario, UavAccess};

/// One link for `GpuEvaluator::links`: a BS sector at `from` towards a receiver at `to`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkQuery {
    pub from: DVec3,
    pub to: DVec3,
    pub sector: Sector,
    /// Which end is a UAV: `from` for an access link, `to` for a backhaul link.
    pub kind: LinkKind,
}

/// What the `links` kernel computes for a link: `propagation::link_loss` and
/// `antenna::sector_gain_dbi`, in f32.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkResult {
    pub loss: LinkLoss,
    pub gain_dbi: f64,
}

/// The kernel's uniform for the scenario's profile and antenna.
fn link_params(s: &Scenario, n: usize) -> LinkParams {
    LinkParams {
        profile: match s.propagation.profile {
            Profile::Tr38901 => PROFILE_38901,
            Profile::Paper => PROFILE_PAPER,
        },
        mechanical: s.mechanical_tilt() as u32,
        n: n as u32,
        uav_access: match s.propagation.uav_access {
            UavAccess::Tr36777 => ACCESS_36777,
            UavAccess::A2g => ACCESS_A2G,
        },
        fc_ghz: s.layout.carrier_ghz as f32,
        max_gain_dbi: s.antenna.max_gain_dbi as f32,
        beamwidth_deg: s.antenna.beamwidth_deg as f32,
        max_attenuation_db: s.antenna.max_attenuation_db as f32,
        a2g: s.propagation.a2g_environment.params().map(|v| v as f32),
    }
}

fn to_result(r: &GpuLinkResult) -> LinkResult {
    LinkResult {
        loss: LinkLoss {
            d2d: r.d2d as f64,
            d3d: r.d3d as f64,
            p_los: r.p_los as f64,
            pl_los_db: r.pl_los_db as f64,
            pl_nlos_db: r.pl_nlos_db as f64,
            pl_db: r.pl_db as f64,
        },
        gain_dbi: r.gain_dbi as f64,
    }
}

/// The `links` kernel over `queries` (at least one), in one dispatch.
pub(super) fn run(ctx: &Context, s: &Scenario, queries: &[LinkQuery]) -> Result<Vec<LinkResult>> {
    let n = queries.len();
    if n > ctx.max_invocations() {
        return Err(Error::Gpu(format!(
            "{n} links exceed one dispatch ({})",
            ctx.max_invocations()
        )));
    }
    let q: Vec<GpuLinkQuery> = queries
        .iter()
        .map(|q| GpuLinkQuery {
            from: q.from.as_vec3().to_array(),
            azimuth_deg: q.sector.azimuth_deg as f32,
            to: q.to.as_vec3().to_array(),
            downtilt_deg: q.sector.downtilt_deg as f32,
            kind: match q.kind {
                LinkKind::Ground => LINK_GROUND,
                LinkKind::Access => LINK_ACCESS,
                LinkKind::Backhaul => LINK_BACKHAUL,
            },
        })
        .collect();
    let out_bytes = (n * size_of::<GpuLinkResult>()) as u64;
    let params = ctx.uniform("links params", bytemuck::bytes_of(&link_params(s, n)));
    let input = ctx.storage("links queries", bytemuck::cast_slice(&q))?;
    let output = ctx.output("links results", out_bytes, true);
    let staging = ctx.staging("links staging", out_bytes);
    let bind = ctx
        .links_bindings
        .bind(&ctx.device, &[&params, &input, &output]);
    ctx.dispatch(
        "links",
        &ctx.links_pipeline,
        &bind,
        n,
        (&output, &staging, out_bytes),
    );
    let r: Vec<GpuLinkResult> = ctx.read_back(&staging, n)?;
    Ok(r.iter().map(to_result).collect())
}
