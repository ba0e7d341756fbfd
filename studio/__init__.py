"""The browser studio (viser) over the engine: GUI state only, never physics."""

# The 3D view's lightings (studio/scene.configure_lighting); here, so that `gaitstudio serve`
# can offer them without importing viser.
LIGHTINGS = ("environment", "plain")
