"""Built-in scene specs (``*.yaml``), loadable by name: ``load_scene("table1")``."""
