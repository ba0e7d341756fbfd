"""The browser studio (viser) over the engine: GUI state only, never physics."""
