"""Pictures: ``render`` (top-down frames of the env), ``video`` (GIF / MP4 of episodes), ``figures``
(the reproduction's figures) and ``formats`` (their file types: png, pdf, svg)."""
