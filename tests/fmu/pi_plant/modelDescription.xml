<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="PiPlant"
  guid="{5f0c2b1e-9a47-4c1e-8d3f-1b2c3d4e5f60}"
  description="PI controller on a first-order plant: dx/dt = -x/tau + (K/tau) u, u = kp e + ki integral(e), e = r - x; RK4 substeps of at most 1 ms"
  generationTool="quadform tests (tests/fmu/pi_plant)"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="pi_plant"
    canHandleVariableCommunicationStepSize="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="tau" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="plant time constant">
      <Real start="1.0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="K" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="plant gain">
      <Real start="2.0"/>
    </ScalarVariable>
    <ScalarVariable name="kp" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="proportional gain">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="ki" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="integral gain">
      <Real start="0.5"/>
    </ScalarVariable>
    <ScalarVariable name="r" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="reference (a step at t = 0)">
      <Real start="1.0"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="initial plant state">
      <Real start="0.0"/>
    </ScalarVariable>
    <ScalarVariable name="x" valueReference="6" causality="output" variability="continuous" initial="calculated" description="plant output">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="7" causality="output" variability="continuous" initial="calculated" description="tracking error r - x">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="8" causality="output" variability="continuous" initial="calculated" description="control input">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="ise" valueReference="9" causality="output" variability="continuous" initial="calculated" description="integral of e^2 dt from 0">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="isu" valueReference="10" causality="output" variability="continuous" initial="calculated" description="integral of u^2 dt from 0">
      <Real unit="s"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
