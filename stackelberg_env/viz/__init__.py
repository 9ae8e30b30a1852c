"""Pictures of finished episodes: ``figures`` (the reproduction's PNGs) and ``video`` (episode
videos). The env's own frames are drawn by :mod:`stackelberg_env.envs.render`; ``viz.render`` is
its older path."""
