"""Follower (obstacle vehicle) models. ``style``: the paper's eq. (20)/(22) best response;
``scripted``: fixed-acceleration stress policies."""
