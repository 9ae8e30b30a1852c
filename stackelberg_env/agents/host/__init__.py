"""Host (leader) decision models. ``stackelberg``: the paper's Stackelberg decision + MPC (Fig. 7)."""
