"""The plant as a design model: trim and linearization of whichever backend a configuration
selects, so the design tools (``autoflight_design.inner_loop``) never need to know which plant
it is.  The trim and the linearization themselves are the plant's (``plant_sim_node.trim``,
``plant_sim_node.linearize``, ``plant_sim_node.jsbsim_trim``, ``plant_sim_node.jsbsim_linearize``)."""

from autoflight_common.params import load_yaml_file

from plant_sim_node.aircraft import AircraftParams


class DesignModel:
    """``trim(tas_mps, alt_m, mass_kg)`` -> TrimPoint and ``linearize(tp)`` -> LinearModel."""

    def __init__(self, plant_params):
        self.backend = str(plant_params.get('backend', 'native'))
        if self.backend == 'jsbsim':
            self.name = str((plant_params.get('jsbsim') or {}).get('aircraft', ''))
            if not self.name:
                raise ValueError('missing parameter plant_sim_node.jsbsim.aircraft')
        elif self.backend == 'native':
            if 'aircraft' not in plant_params:
                raise ValueError('missing parameter plant_sim_node.aircraft')
            self.params = AircraftParams.from_dict(plant_params['aircraft'])
        else:
            raise ValueError(f'unknown plant backend {self.backend!r}')

    def trim(self, tas_mps, alt_m, mass_kg=None):
        if self.backend == 'jsbsim':
            from plant_sim_node.jsbsim_trim import trim_jsbsim
            return trim_jsbsim(self.name, tas_mps, alt_m, mass_kg=mass_kg)
        from plant_sim_node.trim import trim_level
        return trim_level(self.params, tas_mps, alt_m, mass_kg=mass_kg)

    def linearize(self, tp):
        if self.backend == 'jsbsim':
            from plant_sim_node.jsbsim_linearize import linearize_jsbsim
            return linearize_jsbsim(self.name, tp)
        from plant_sim_node.linearize import linearize
        return linearize(self.params, tp)


def load_design_model(config_path):
    """The DesignModel of the plant_sim_node section of a parameter file."""
    data = load_yaml_file(config_path) or {}
    p = (data.get('plant_sim_node') or {}).get('ros__parameters') or {}
    return DesignModel(p)
