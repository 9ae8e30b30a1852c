"""Decision models of the agents: ``host/`` (the leader's models), ``followers/`` (the obstacle
vehicles' models), ``responses`` (how the host anticipates followers)."""
