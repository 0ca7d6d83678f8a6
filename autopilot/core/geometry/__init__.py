"""Angles, frames and latitude/longitude around a home point. Pure."""
