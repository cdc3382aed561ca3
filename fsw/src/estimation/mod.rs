//! On-board estimation of the atmosphere (thesis ch. 13): the wind by direct computation
//! with its predicted error ([`wind`]), the forward prediction of the wind below
//! ([`wind_prediction`]) and the density extended Kalman filter ([`density`]).

pub mod density;
pub mod wind;
pub mod wind_prediction;
