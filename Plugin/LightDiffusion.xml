<ServerManagerConfiguration>
  <!-- The properties both filters share; never shown in a menu. -->
  <ProxyGroup name="light_diffusion_internal">
    <SourceProxy name="LightDiffusionBase" class="vtkLightDiffusion" label="Light Diffusion Base">
      <Documentation
        long_help="Injects light at seed points and diffuses it through the volume, following the structures of the scalar field."
        short_help="Diffuse light from seed points through an image volume.">
        Light Diffusion solves the diffusion approximation of the radiative transfer equation,
        d(phi)/d(tau) = div(D grad phi) - Ka phi + q, on the points of an image, with light
        sources at the seed points (Murray, Baril and Granier, "Volume Exploration with Light
        Diffusion", j.FIG 2018). The scalars are mapped to the diffusion coefficient D and the
        absorption Ka, so that light stays inside the structure it was injected into, like a
        contrast agent under fluoroscopy. The output adds the point arrays Fluence (phi) and
        Irradiance (E = -D grad phi) to the input image, and Brightness (the fluence on a log
        scale in [0, 1], for display); its field data records the iterations, time step,
        stability limit, backend, device and wall time. Lengths are in the units of the image
        spacing. With every property left alone, Apply solves the steady state of one seed at
        the centre of the data, with the contrast taken from the image's median gradient, and
        shows it as a Volume coloured by Brightness.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection" port_index="0">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1" optional="1"/>
        <Documentation>The image volume (vtkImageData) with a point scalar array.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars" command="SetInputArrayToProcess"
                            element_types="0 0 0 0 2" number_of_elements="5" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>
          The point scalar array that the Gradient and Transfer Function modes map to D and Ka
          (any numeric type, one component; NaN or infinite values are refused).
        </Documentation>
      </StringVectorProperty>
      <!-- medium -->
      <IntVectorProperty name="DiffusionMode" command="SetDiffusionMode" number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Constant"/>
          <Entry value="1" text="Gradient (edge stopping)"/>
          <Entry value="2" text="Transfer Function"/>
          <Entry value="3" text="Point Array"/>
        </EnumerationDomain>
        <Documentation>
          How the diffusion coefficient D is obtained. Constant: D0 everywhere. Gradient:
          D = D0 / (1 + (|grad s| / kappa)^2), so light spreads through homogeneous regions and is
          held back at edges (the paper's mapping). Transfer Function: piecewise linear in the
          scalar. Point Array: read from the array chosen as Diffusion Array (for a physical
          optical model, D = 1/(3 (mu_a + mu_s'))).
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="DiffusionCoefficient" command="SetDiffusionCoefficient"
                            number_of_elements="1" default_values="1.0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          D in homogeneous regions (Gradient mode) or everywhere (Constant mode), in spacing
          units. With albedo-based absorption it sets the diffusion length sqrt(D/Ka) = sqrt(3) D / sqrt(1 - albedo).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="DiffusionMode" values="0 1"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="GradientContrast" command="SetGradientContrast"
                            number_of_elements="1" default_values="0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          kappa, in scalar units per spacing unit: the gradient magnitude at which D falls to
          half of D0. Lower it to confine the light more strongly (too low and it stops short);
          raise it to let light cross weaker edges (too high and it overflows). 0 (the default)
          takes the image's median gradient magnitude (over the points where it is not 0), so
          that the same data in other units (HU, 0-255, 0-1) gives the same light; the value
          used is in the field data (LightDiffusionGradientContrast). The CT recipe uses 25 HU/mm.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="DiffusionMode" value="1"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="DiffusionTransferFunction" command="SetDiffusionValue" set_number_command="SetNumberOfDiffusionValues"
                            use_index="1" repeat_command="1" number_of_elements_per_command="1" number_of_elements="4"
                            default_values="0 1 1 1">
        <Documentation>
          Pairs (scalar, D) of the piecewise-linear map used in Transfer Function mode, e.g.
          [-1000, 1, -500, 0.01]. Values outside the points are clamped; D must be >= 0 and each
          scalar may appear once. An odd number of values (a scalar without its D) is refused
          with an error, not truncated.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="DiffusionMode" value="2"/>
        </Hints>
      </DoubleVectorProperty>
      <StringVectorProperty name="SelectDiffusionArray" label="Diffusion Array" command="SetInputArrayToProcess"
                            element_types="0 0 0 0 2" number_of_elements="5" default_values="1">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array giving D (>= 0) in Point Array mode.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="DiffusionMode" value="3"/>
        </Hints>
      </StringVectorProperty>
      <IntVectorProperty name="AbsorptionMode" command="SetAbsorptionMode" number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Albedo"/>
          <Entry value="1" text="Constant"/>
          <Entry value="2" text="Transfer Function"/>
          <Entry value="3" text="Point Array"/>
        </EnumerationDomain>
        <Documentation>
          How the absorption Ka is obtained. Albedo: Ka = (1 - albedo) Kt with Kt = 1/(3D), so
          regions where D is small (edges) also absorb, which drains light out of narrow tubes.
          Constant (default): Ka everywhere; edges then only block the light. Transfer
          Function: piecewise linear in the scalar. Point Array: read from the array chosen as
          Absorption Array (mu_a for a physical optical model).
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Albedo" command="SetAlbedo" number_of_elements="1" default_values="0.995">
        <DoubleRangeDomain name="range" min="0" max="1"/>
        <Documentation>
          Scattering albedo Ks/Kt in [0, 1]. 1 is no absorption (light overflows the structure
          given enough time); lower values absorb more and keep the light near the seed.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="AbsorptionMode" value="0"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="AbsorptionCoefficient" command="SetAbsorptionCoefficient"
                            number_of_elements="1" default_values="3e-4">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Ka in inverse spacing units, in Constant mode. The light travels about sqrt(D/Ka) (58 spacing units with the defaults) before it is absorbed.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="AbsorptionMode" value="1"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="AbsorptionTransferFunction" command="SetAbsorptionValue" set_number_command="SetNumberOfAbsorptionValues"
                            use_index="1" repeat_command="1" number_of_elements_per_command="1" number_of_elements="4"
                            default_values="0 0 1 0">
        <Documentation>
          Pairs (scalar, Ka) of the piecewise-linear map used in Transfer Function mode; clamped
          outside the points; Ka must be >= 0 and each scalar may appear once. An odd number of
          values is refused with an error, not truncated.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="AbsorptionMode" value="2"/>
        </Hints>
      </DoubleVectorProperty>
      <StringVectorProperty name="SelectAbsorptionArray" label="Absorption Array" command="SetInputArrayToProcess"
                            element_types="0 0 0 0 2" number_of_elements="5" default_values="2">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array giving Ka (>= 0) in Point Array mode.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="AbsorptionMode" value="3"/>
        </Hints>
      </StringVectorProperty>
      <!-- sources -->
      <IntVectorProperty name="EmissionMode" command="SetEmissionMode" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Continuous"/>
          <Entry value="1" text="Impulse"/>
        </EnumerationDomain>
        <Documentation>
          Continuous: every seed keeps emitting (steady injection; the fluence tends to a steady
          state). Impulse: the seeds inject their energy once at tau = 0 and it then spreads and
          decays.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="SourceStrength" command="SetSourceStrength" number_of_elements="1" default_values="1.0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Energy per unit tau emitted by each seed (Continuous), or injected once (Impulse). The
          fluence is proportional to it.
        </Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SourceRadius" command="SetSourceRadius" number_of_elements="1" default_values="0.0">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Each seed emits evenly into the voxels within this distance (world units); 0 emits into
          the nearest voxel only.
        </Documentation>
      </DoubleVectorProperty>
      <!-- solver -->
      <IntVectorProperty name="Solver" command="SetSolver" number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Time Stepping"/>
          <Entry value="1" text="Steady State"/>
        </EnumerationDomain>
        <Documentation>
          Time Stepping: explicit FTCS iterations; the result is the fluence after Number Of
          Iterations steps, and one can watch the light spread. Steady State: the converged
          fluence of the same discrete equation (continuous emission), solved directly with
          preconditioned conjugate gradients, typically tens of times faster than stepping to
          convergence. There, Number Of Iterations bounds the CG iterations (0: automatic) and
          Convergence Tolerance is the true relative residual ||q - A phi|| / ||q|| of the
          output fluence, which the field data reports as LightDiffusionRelativeChange; single
          precision reaches 1e-7 to 1e-4 by the medium's contrast (below that it warns: use
          Double or a looser tolerance). Steady State is the default: a converged picture on the
          first Apply; choose Time Stepping to watch the light move.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="GhostLayers" command="SetGhostLayers" number_of_elements="1"
                         default_values="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="64"/>
        <Documentation>
          Only when ParaView runs on several MPI ranks (pvserver or pvbatch under mpirun): each
          rank iterates its own piece of the image and refreshes this many layers of ghost
          points from its neighbours every this many iterations. The result is the same as a
          serial run for any value; larger values send fewer, larger messages and repeat a
          little work near piece boundaries (measured in Testing/Benchmarks/RESULTS.md). The
          distributed run needs Resolution Factor = Full; the steady-state solver exchanges one
          layer per conjugate-gradient iteration.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="Preconditioner" command="SetPreconditioner" number_of_elements="1"
                         default_values="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Jacobi"/>
          <Entry value="1" text="Multigrid"/>
        </EnumerationDomain>
        <Documentation>
          Steady State only: what preconditions the conjugate gradients. Multigrid (default):
          one W-cycle per iteration over coarse grids built from the medium's face coefficients
          (D jumps and D = 0 walls are respected, anisotropic voxels are coarsened along their
          strongly coupled axes first); far fewer iterations than Jacobi, nearly independent of
          the grid size, and the coarse grids are kept while only the seeds move. Jacobi:
          diag(A), cheaper per iteration; the number of iterations grows with the grid. The
          result is the same solution within Convergence Tolerance. Distributed (MPI) runs use
          Jacobi: multigrid runs on one process only.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ResolutionFactor" command="SetResolutionFactor" number_of_elements="1" default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="1" text="Full"/>
          <Entry value="2" text="Half (8x fewer points)"/>
          <Entry value="4" text="Quarter (64x fewer points)"/>
        </EnumerationDomain>
        <Documentation>
          Solve on a grid coarser by 2 or 4 along each axis and interpolate Fluence and
          Irradiance back to the input grid: much faster and smaller, less accurate (the measured
          trade is in Testing/SPEED-ACCURACY.md). Walls stay closed (coarse D is the harmonic mean
          of each block). Number Of Iterations counts coarse steps, each 4 or 16 times longer.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfIterations" command="SetNumberOfIterations" number_of_elements="1" default_values="0">
        <IntRangeDomain name="range" min="0"/>
        <Documentation>
          FTCS iterations to run. 0 chooses max(100, (largest dimension / 2)^2): enough for light
          to spread over half the volume in a homogeneous medium. Light moves at most one voxel
          per iteration.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="ConvergenceTolerance" command="SetConvergenceTolerance" number_of_elements="1" default_values="1e-4">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Stop early when the relative change of one iteration, ||phi' - phi|| / ||phi'||, falls
          below this (0 disables the test and runs all iterations). With the Steady State solver:
          the true relative residual ||q - A phi|| / ||q|| to reach (0: 1e-6). The default 1e-4
          is above single precision's rounding floor (1e-7 to 1e-4 by the medium's contrast);
          below the floor the solve ends not converged with a warning.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="BoundaryCondition" command="SetBoundaryCondition" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Vacuum"/>
          <Entry value="1" text="Reflective"/>
        </EnumerationDomain>
        <Documentation>
          Vacuum: light leaves through the faces of the image (phi = 0 one voxel outside).
          Reflective: no flux through the faces; without absorption the energy is conserved.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TimeStepMode" command="SetTimeStepMode" number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Fraction Of Stability Limit"/>
          <Entry value="1" text="Explicit"/>
        </EnumerationDomain>
        <Documentation>
          The filter computes the largest stable step for the actual medium and spacing. Take a
          fraction of it (default), or give an explicit step, which is refused if over the limit.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="TimeStepFraction" command="SetTimeStepFraction" number_of_elements="1" default_values="0.9" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1"/>
        <Documentation>Fraction (0, 1] of the stability limit used as the time step.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="TimeStepMode" value="0"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="TimeStep" command="SetTimeStep" number_of_elements="1" default_values="0.0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Explicit time step in tau (spacing units); must not exceed the stability limit.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="TimeStepMode" value="1"/>
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="ConvergenceCheckInterval" command="SetConvergenceCheckInterval" number_of_elements="1"
                         default_values="20" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1"/>
        <Documentation>
          Iterations between convergence measurements and progress updates. Each measurement
          reads a few bytes per row of the active region from the device.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="IterationsPerTimeStep" command="SetIterationsPerTimeStep" number_of_elements="1" default_values="0">
        <IntRangeDomain name="range" min="0"/>
        <Documentation>
          With a value n > 0 (and Time Stepping), the filter offers time steps 0, n, 2n, ... up
          to Number Of Iterations, so that Play in the animation toolbar shows the light
          spreading frame by frame. The time value is the iteration count (tau = time x the
          time step recorded in the field data). A later frame continues from the previous one;
          an earlier frame is recomputed from 0. 0 (default): one result, no time steps.
          At most 100000 time steps are offered (every pipeline update copies the list): a
          smaller n is refused with the least n that the iteration count allows.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="TimestepValues" information_only="1" repeatable="1">
        <TimeStepsInformationHelper/>
        <Documentation>The time steps the filter offers (iteration counts).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ComputeHistory" command="SetComputeHistory" number_of_elements="1" default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>
          Fill the second output (History) with a table, one row per Convergence Check Interval
          iterations: iteration, tau, relative change, total, injected, absorbed and outflowing
          energy; show it in a Line Chart View. Off costs nothing.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="UseInitialFluence" command="SetUseInitialFluence" number_of_elements="1" default_values="0" panel_visibility="advanced">
        <BooleanDomain name="bool"/>
        <Documentation>
          Start from the fluence in the Initial Fluence array instead of zero: resumes an earlier
          run from its Fluence output (apply this filter to the output of another), or sets up a
          given initial state. The seeds then add to it (and may lie outside the image).
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="SelectInitialFluenceArray" label="Initial Fluence" command="SetInputArrayToProcess"
                            element_types="0 0 0 0 2" number_of_elements="5" default_values="3" panel_visibility="advanced">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array (>= 0) holding the initial fluence, when Use Initial Fluence is on.</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="UseInitialFluence" value="1"/>
        </Hints>
      </StringVectorProperty>
      <IntVectorProperty name="ComputeIrradiance" command="SetComputeIrradiance" number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>
          Also output the Irradiance vector E = -D grad(phi) (3 floats per point; for glyphs and
          stream lines), in world axes: an image with a direction matrix R gets R times the
          gradient along its index axes. Off saves its memory and time.
        </Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ComputeBrightness" command="SetComputeBrightness" number_of_elements="1" default_values="1">
        <BooleanDomain name="bool"/>
        <Documentation>
          Also output Brightness = 1 + log10(Fluence / max Fluence) / Brightness Decades,
          clamped to [0, 1], as the active scalars: the volume rendering that Apply shows, with
          ParaView's default linear transfer function, then shows that many decades of light
          rather than only the hottest voxels. A volume representation takes the first point
          array by name, which is why it is called Brightness: it comes before the usual input
          names (CT, ImageFile, MetaImage, RTData, scalars). Fluence and Irradiance keep their
          values. Off saves one float per point.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="BrightnessDecades" command="SetBrightnessDecades" number_of_elements="1" default_values="4">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          The decades below the peak fluence that Brightness spans (Brightness 0 at max/10^d and
          below, 1 at the peak); finite and > 0.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="ComputeBrightness" value="1"/>
        </Hints>
      </DoubleVectorProperty>
      <!-- automatic medium -->
      <IntVectorProperty name="AutomaticContrast" command="SetAutomaticContrast" number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>
          Choose kappa (Gradient mode) from the data around the seeds instead of Gradient
          Contrast: the geometric mean of the median gradient magnitude (the noise) and of the
          median of the top decile (the walls) within Automatic Radius of the seeds, at least 3
          times the noise gradient. The chosen value is in the output's field data
          (LightDiffusionGradientContrast).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="DiffusionMode" value="1"/>
        </Hints>
      </IntVectorProperty>
      <IntVectorProperty name="AutomaticAbsorption" command="SetAutomaticAbsorption" number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>
          Replace the Absorption Mode with a field chosen from the data around the seeds: Ka is
          the Absorption Coefficient for values like the seeded structure (the median within
          Source Radius of the seeds, read through 3x3x3 medians) within a window w of that value,
          and 10 D0/h^2 (light absorbed within a fraction of a voxel) beyond 1.5 w, linear in
          between. w is the distance to the value of its walls (the median value of the
          high-gradient voxels near the seeds; where that lies less than half-way from the
          structure's value to Otsu's two-class threshold of the 3x3x3 medians near the seeds,
          as when the structure's own noise or texture makes most of the steep gradients, the
          threshold instead), so that the structure's thin and partial-volume
          parts keep their light; it narrows to 20 times the spread of the structure's own
          values (1.4826 times their median absolute deviation) only where the values between
          that and the walls' form a class of their own (more homogeneous points in that band
          than in the structure's class, over the whole volume): a neighbouring material close
          to the structure's, with no wall between (lungs beside airways), then absorbs too.
          Light that leaks through a wall then goes no further.
        </Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="AutomaticRadius" command="SetAutomaticRadius" number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Radius (world units) of the neighbourhood of the seeds read by Automatic Contrast and
          Automatic Absorption; 0 takes max(12 hmin, 3 hmax) for the smallest and largest
          spacings: 12 voxels on isotropic data, and at least 3 voxels along the coarsest axis
          on thick slices (0.6 x 0.6 x 5 mm: 15 mm). It should reach the walls of the seeded
          structure.
        </Documentation>
      </DoubleVectorProperty>
      <!-- region of interest -->
      <DoubleVectorProperty name="RegionThreshold" command="SetRegionThreshold" number_of_elements="1" default_values="0">
        <DoubleRangeDomain name="range" min="0" max="1"/>
        <Documentation>
          0 (default): no region. A value t in (0, 1]: add the point array Region (0/1), the
          points whose normalised fluence reaches t, and diagnostics in the field data:
          LightDiffusionEdgeFlowFraction (the share of the light flow that crosses edge faces,
          where D is below D0/2), LightDiffusionOpenBoundaryFraction (the share of the
          region's boundary that opens onto more of the seeded structure) and LightDiffusionRegionAdvice, read
          from the solution alone. It starts with "ok" (the region ends at walls and the light stays
          inside them), "stops short", "overflow" or "overflow and stops short", then says why and,
          after " - ", what to change: "lower GradientContrast" (the light crosses the walls: over
          half its flow, unless the region stays sealed inside them, or D near D0 all through a
          region that ends inside the structure), "lower
          RegionDecay" / "raise RegionThreshold" (over 10 % of the region is background, or it covers
          over half the volume), "lower AbsorptionCoefficient" and "use Precision Double" (the region
          ends where the fluence is below 1e-7 of its peak), "raise GradientContrast" (D inside the
          structure below 3 % of D0: the light diffuses only a short way), "lower
          AbsorptionCoefficient" (the absorption does that), "raise RegionDecay" / "lower
          RegionThreshold" (the criterion is stricter than the light's fall). "no edges (constant D)":
          no walls to judge by. Its evidence: LightDiffusionDarkFraction, LightDiffusionRegionDiffusion,
          LightDiffusionMediumFall, LightDiffusionBackgroundFraction, LightDiffusionUnlikeBoundaryFraction (with relays also LightDiffusionRegionRelays, the relays kept).
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="RegionScale" command="SetRegionScale" number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Linear"/>
          <Entry value="1" text="Logarithmic"/>
          <Entry value="2" text="Local"/>
        </EnumerationDomain>
        <Documentation>
          How the region is drawn from the fluence (default: Local). Linear: phi / max(phi) reaches Region
          Threshold. Logarithmic: 1 + log10(phi / max(phi)) / Region Decades (clamped to
          [0, 1]) reaches it. Local: the points reached from the seeds by steps between
          neighbours across which ln(phi) falls by at most Region Decay per voxel: light falls
          slowly inside a structure it diffuses through and steeply across its walls and in the
          absorbing surroundings, whatever the fluence's level, so the region can follow a
          structure along which the fluence falls by many decades (Region Threshold then only
          turns the region on; with Seed Label Array, DominantSeed uses the logarithmic scale).
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="RegionThreshold" value="0" inverse="1"/>
        </Hints>
      </IntVectorProperty>
      <DoubleVectorProperty name="RegionDecades" command="SetRegionDecades" number_of_elements="1"
                            default_values="4" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>Decades of fluence below the maximum that the logarithmic scale maps to [0, 1] (> 0).</Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="RegionScale" value="1"/>
        </Hints>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="RegionDecay" command="SetRegionDecay" number_of_elements="1"
                            default_values="0.5" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Local scale: the most ln(phi) may fall per voxel (the smallest spacing; a step of h
          along an axis may fall by Region Decay h / hmin) along a path from the seeds for the
          path to stay in the region (> 0; default 0.5, chosen on the tuning phantoms and CT of
          Testing/Regions). A step away from the nearest seed may fall by ln(r_q / r_p) more (r:
          the distance to that seed, at least one voxel): the 1/r spreading of the light from a
          seed smaller than the structure, which the decay is not meant to judge.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="RegionScale" value="2"/>
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="RegionRelays" command="SetRegionRelays" number_of_elements="1"
                         default_values="4" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="16"/>
        <Documentation>
          Local scale: how many times at most the light is relayed where the region ends in the
          dark (0: never; at most 16; default 4: the tuning phantoms of Testing/Regions use up to 3).
          Where the region's boundary meets fluence below 1e-5 of the
          peak of the solve that lit it, the local fall tells nothing (the fluence is at the
          solve's resolution): those boundary points whose dark neighbour is a way on (its value
          within the automatic absorption's inner window and its gradient below the walls')
          become a distributed source, the steady state of the same medium is solved again (on
          the run's backend) and the region grows on from them by the same Region Decay, with
          each source's spreading allowance. A dark neighbour beyond a wall or unlike the
          structure is where the structure ends, so no light is relayed there: that keeps relays
          out of similar tissue next to the structure. Relays stop when no boundary point is
          dark and a way on, when one adds nothing, or when over 10 % of what one adds is
          background (that relay is undone). It assumes the walls stop relayed light as they
          stop the first. Only
          the Region output changes, never Fluence; relays need a serial run at Resolution
          Factor 1. Each relay costs about one steady solve.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="RegionScale" value="2"/>
        </Hints>
      </IntVectorProperty>
      <StringVectorProperty name="SeedLabelArray" command="SetSeedLabelArray" number_of_elements="1"
                            default_values="" panel_visibility="advanced">
        <Documentation>
          Name of an integer point array of the seeds (empty: none). When set, one diffusion
          runs per distinct label (labels >= 1), and the output holds Fluence_label for each
          label, Fluence (their sum) and DominantSeed: the label with the highest normalised
          fluence at each point, 0 where none reaches Region Threshold (where no light arrives,
          when the threshold is 0). Region is then the union. Each label costs about one more run.
        </Documentation>
      </StringVectorProperty>
      <!-- device -->
      <IntVectorProperty name="Backend" command="SetBackend" number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="OpenCL"/>
          <Entry value="1" text="C++ Reference"/>
        </EnumerationDomain>
        <Documentation>
          OpenCL runs on any OpenCL 1.2 device (GPUs, or CPUs through PoCL). The C++ reference
          backend computes in double precision on one core; it is used automatically, with a
          warning, when no OpenCL platform is installed.
        </Documentation>
      </IntVectorProperty>
      <StringVectorProperty name="Device" command="SetDevice" number_of_elements="1" default_values="" panel_visibility="advanced">
        <Documentation>
          OpenCL device: empty takes the first GPU, else the first device; otherwise a
          case-insensitive part of "platform / device name" (e.g. "pthread" or "NVIDIA"). A name
          that matches no device is an error that lists the available ones.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="Backend" value="0"/>
        </Hints>
      </StringVectorProperty>
      <StringVectorProperty name="StepKernel" command="SetStepKernel" number_of_elements="1" default_values="" panel_visibility="advanced">
        <Documentation>
          OpenCL time-step kernel. Empty (the default): chosen by measurement the first time a
          device meets a problem class (precision, D field, absorption, boundary, plane size),
          timing the candidates on a slab of the grid in well under a second, and cached per
          device in $XDG_CACHE_HOME/LightDiffusion/step-kernels.txt (or the file named by the
          environment variable LD_STEP_KERNEL_CACHE; "off": no file). Otherwise one of points,
          split, vector, fused, fused:STEPS (steps per pass through the cache) or
          fused:STEPS:ROWS (and rows per tile), or faces in the same three forms (fused, with
          the harmonic-mean faces of a D field stored once per medium instead of divided in
          every pass: 3 values per point more device memory; not with half storage). All kernels give the same bits; this property
          wins over the environment variable LD_STEP_KERNEL, which wins over the cache. The
          output's field data LightDiffusionStepKernel says which kernel ran and how it was
          chosen.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="Backend" value="0"/>
        </Hints>
      </StringVectorProperty>
      <DoubleVectorProperty name="DeviceMemoryLimit" command="SetDeviceMemoryLimit" number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>
          Device memory (MiB) the OpenCL backend may hold for the state and the medium; 0 uses
          the device's own limits. A problem that needs more runs on the C++ reference backend
          instead, with a warning that gives the bytes needed (same result, slower). On several
          MPI ranks, if any rank falls back, all do.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="Backend" value="0"/>
        </Hints>
      </DoubleVectorProperty>
      <IntVectorProperty name="Precision" command="SetPrecision" number_of_elements="1" default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Single"/>
          <Entry value="1" text="Double"/>
          <Entry value="2" text="Half (storage)"/>
        </EnumerationDomain>
        <Documentation>
          Arithmetic and storage precision of the OpenCL backend. Double needs a device with
          cl_khr_fp64 and twice the memory. Half (storage) keeps the fluence, D and Ka as
          16-bit halves and computes in single precision: half the memory of Single (6 bytes
          per voxel with a D field instead of 12), about 3 significant digits, and fluence
          below 6e-8 of the brightest source's scale becomes 0. For time stepping only (the
          Steady State solver refuses it); the C++ reference backend ignores it and computes
          in double, with a warning.
        </Documentation>
        <Hints>
          <PropertyWidgetDecorator type="GenericDecorator" mode="visibility" property="Backend" value="0"/>
        </Hints>
      </IntVectorProperty>

      <PropertyGroup label="Seeds">
        <Property name="EmissionMode"/>
        <Property name="SourceStrength"/>
        <Property name="SourceRadius"/>
      </PropertyGroup>
      <PropertyGroup label="Medium">
        <Property name="SelectInputScalars"/>
        <Property name="DiffusionMode"/>
        <Property name="DiffusionCoefficient"/>
        <Property name="GradientContrast"/>
        <Property name="DiffusionTransferFunction"/>
        <Property name="SelectDiffusionArray"/>
        <Property name="AbsorptionMode"/>
        <Property name="Albedo"/>
        <Property name="AbsorptionCoefficient"/>
        <Property name="AbsorptionTransferFunction"/>
        <Property name="SelectAbsorptionArray"/>
        <Property name="AutomaticContrast"/>
        <Property name="AutomaticAbsorption"/>
        <Property name="AutomaticRadius"/>
      </PropertyGroup>
      <PropertyGroup label="Region">
        <Property name="RegionThreshold"/>
        <Property name="RegionScale"/>
        <Property name="RegionDecades"/>
        <Property name="RegionDecay"/>
        <Property name="RegionRelays"/>
        <Property name="SeedLabelArray"/>
      </PropertyGroup>
      <PropertyGroup label="Solver">
        <Property name="Solver"/>
        <Property name="ResolutionFactor"/>
        <Property name="NumberOfIterations"/>
        <Property name="ConvergenceTolerance"/>
        <Property name="BoundaryCondition"/>
        <Property name="TimeStepMode"/>
        <Property name="TimeStepFraction"/>
        <Property name="TimeStep"/>
        <Property name="ConvergenceCheckInterval"/>
        <Property name="IterationsPerTimeStep"/>
        <Property name="ComputeHistory"/>
        <Property name="UseInitialFluence"/>
        <Property name="SelectInitialFluenceArray"/>
        <Property name="ComputeIrradiance"/>
        <Property name="GhostLayers"/>
        <Property name="ComputeBrightness"/>
        <Property name="BrightnessDecades"/>
        <Property name="Preconditioner"/>
      </PropertyGroup>
      <PropertyGroup label="Device">
        <Property name="Backend"/>
        <Property name="Device"/>
        <Property name="StepKernel"/>
        <Property name="DeviceMemoryLimit"/>
        <Property name="Precision"/>
      </PropertyGroup>
    </SourceProxy>
  </ProxyGroup>
  <!-- The Point Cloud of the seed widget: one seed at the centre of the data by default. -->
  <ProxyGroup name="light_diffusion_seeds">
    <SourceProxy name="PointSource" class="vtkLightDiffusionSeedSource" label="Point Cloud">
      <Documentation short_help="Seed points in a ball around a centre.">
        NumberOfPoints random points within Radius of Center (a vtkPointSource). Until Center is
        moved from (0, 0, 0), the points are placed around the centre of Light Diffusion's input
        image instead, so that the first Apply, or a script that creates the filter before its
        reader has run, seeds the data's centre.
      </Documentation>
      <DoubleVectorProperty name="Center" command="SetCenter" number_of_elements="3" default_values="0 0 0" animateable="1">
        <BoundsDomain name="range" mode="normal" default_mode="mid">
          <RequiredProperties>
            <Property name="DummyInput" function="Input"/>
          </RequiredProperties>
        </BoundsDomain>
        <Documentation>
          The centre of the ball of seeds (world coordinates); (0, 0, 0), before it is moved,
          stands for the centre of the input image.
        </Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="NumberOfPoints" command="SetNumberOfPoints" number_of_elements="1" default_values="1" animateable="1">
        <IntRangeDomain name="range" min="1"/>
        <Documentation>The number of seed points (1: a single seed at Center).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Radius" command="SetRadius" number_of_elements="1" default_values="0" animateable="1">
        <DoubleRangeDomain name="range" min="0"/>
        <Documentation>The radius of the ball the points are drawn in (0: all at Center).</Documentation>
      </DoubleVectorProperty>
      <InputProperty name="DummyInput" is_internal="1">
        <Documentation>The filter's input, linked here for the bounds of the Center widget.</Documentation>
      </InputProperty>
      <PropertyGroup label="Point Cloud Parameters" panel_widget="InteractiveSphere">
        <Property function="Center" name="Center"/>
        <Property function="Radius" name="Radius"/>
        <Property function="Input" name="DummyInput"/>
      </PropertyGroup>
      <Hints>
        <ProxyList>
          <Link name="DummyInput" with_property="Input"/>
        </ProxyList>
      </Hints>
    </SourceProxy>
  </ProxyGroup>
  <ProxyGroup name="filters">
    <!-- Seeds from a widget (Point Cloud, Line), like the Stream Tracer's "Seed Type". -->
    <SourceProxy name="LightDiffusion" class="vtkLightDiffusion" label="Light Diffusion"
                 base_proxygroup="light_diffusion_internal" base_proxyname="LightDiffusionBase">
      <Documentation
        long_help="Injects light at seed points and diffuses it through the volume, following the structures of the scalar field."
        short_help="Diffuse light from seed points through an image volume.">
        Light Diffusion solves the diffusion approximation of the radiative transfer equation
        on the points of an image, with light sources at the seed points chosen with a widget
        (Point Cloud or Line). See "Light Diffusion With Custom Source" to take the seeds
        from any point set of the pipeline.
      </Documentation>
      <InputProperty name="Source" command="SetInputConnection" port_index="1" label="Seed Type">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
        </ProxyGroupDomain>
        <!-- Listed explicitly so that the Point Cloud comes first and is the default. -->
        <ProxyListDomain name="proxy_list">
          <Proxy group="light_diffusion_seeds" name="PointSource"/>
          <Proxy group="extended_sources" name="HighResLineSource"/>
        </ProxyListDomain>
        <Documentation>
          The seed points where light is injected: a Point Cloud (by default one point, radius
          0, at the centre of the data: until its Center is moved from (0, 0, 0) the seeds
          follow the centre of the input image, also in a script that creates the filter before
          its reader has run) or points along a Line. Seeds outside the image are reported and
          ignored. To use any other dataset's points as seeds, use "Light Diffusion With Custom
          Source".
        </Documentation>
      </InputProperty>
      <OutputPort name="Output" index="0"/>
      <OutputPort name="History" index="1"/>
      <Hints>
        <ShowInMenu category="Light Diffusion"/>
        <!-- Apply shows the light as a volume (coloured by Brightness, the first point array by name) and opens no
             view for the History table; the user can still show it in a spreadsheet. -->
        <RepresentationType view="RenderView" type="Volume" port="0"/>
        <View type="None" port="1"/>
      </Hints>
    </SourceProxy>
    <!-- Seeds from any dataset's points, like "Stream Tracer With Custom Source". -->
    <SourceProxy name="LightDiffusionWithCustomSource" class="vtkLightDiffusion"
                 label="Light Diffusion With Custom Source"
                 base_proxygroup="light_diffusion_internal" base_proxyname="LightDiffusionBase">
      <Documentation
        long_help="Light Diffusion with the seed points taken from any point set in the pipeline."
        short_help="Diffuse light from the points of another dataset.">
        The same filter as Light Diffusion, with the seeds taken from the points of any
        vtkPointSet in the pipeline (a .vtp file, a picked selection extracted as points,
        another filter's output) instead of a seed widget.
      </Documentation>
      <InputProperty name="Source" command="SetInputConnection" port_index="1" label="Seed Source">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkPointSet"/>
        </DataTypeDomain>
        <Documentation>Any point set whose points are the seeds; points outside the image are ignored.</Documentation>
      </InputProperty>
      <OutputPort name="Output" index="0"/>
      <OutputPort name="History" index="1"/>
      <Hints>
        <ShowInMenu category="Light Diffusion"/>
        <!-- Apply shows the light as a volume (coloured by Brightness, the first point array by name) and opens no
             view for the History table; the user can still show it in a spreadsheet. -->
        <RepresentationType view="RenderView" type="Volume" port="0"/>
        <View type="None" port="1"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
