"""Pictures of finished episodes: ``video`` (GIF / MP4 of episodes), ``figures`` (the reproduction's
figures) and ``formats`` (their file types: png, pdf, svg). The env's own frames are drawn by
:mod:`stackelberg_env.envs.render`; ``viz.render`` is its older path."""
