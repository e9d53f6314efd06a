"""The vehicle: parameters (:mod:`~mplib.vehicle.params`), the tire (:mod:`~mplib.vehicle.tire`)
and the one CasADi model every numeric function derives from (:mod:`~mplib.vehicle.model`)."""
