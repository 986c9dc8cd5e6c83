"""ServoDyn's control, shared by every structural backend: generator torque and blade pitch.

* :mod:`.simple_vs`: ServoDyn's simple variable-speed torque law (``VSContrl = 1``).
* :mod:`.bladed`: :class:`~.bladed.BladedDLL`, a controller library (ROSCO) called through ctypes as ServoDyn does.
* :mod:`.avrswap`: the ``avrSWAP`` records ServoDyn fills and reads (:class:`~.avrswap.ServoInputs`).
* :mod:`.servodyn`: :class:`~.servodyn.BladedInterface` (ServoDyn's DLL call sequence and outputs).
* :mod:`.pitch`: ServoDyn's pitch command and how ElastoDyn uses it.
* :mod:`.coupling`: OpenFAST's loose coupling of ServoDyn (:class:`~.coupling.LooseServoCoupling`).
* :mod:`.rosco`: locating ROSCO's compiled controller and checking its input file.
* :mod:`.replay`: open-loop replay of an OpenFAST output file through a DLL.
"""
