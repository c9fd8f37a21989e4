<ServerManagerConfiguration>
  <!-- "Shadowless Volume": ParaView's Volume representation of image data with
       vtkAmbientFieldVolumeMapper (docs/plugin.md). Each property maps one-to-one onto the
       mapper's setter of the same name (forwarded by vtkAmbientFieldVolumeRepresentation);
       ranges and defaults are those of Rendering/Core/shadowless/Limits.h, and
       Plugin/Testing/Python/test_plugin_xml.py fails when they drift apart. -->
  <ProxyGroup name="representations">
    <RepresentationProxy name="ShadowlessVolumeRepresentation"
                         class="vtkAmbientFieldVolumeRepresentation"
                         processes="client|renderserver|dataserver"
                         base_proxygroup="representations"
                         base_proxyname="UniformGridVolumeRepresentation">
      <Documentation>
        The UniformGridVolumeRepresentation (Volume) with vtkAmbientFieldVolumeMapper:
        volume rendering lit by a precomputed ambient light field from many disc lights
        around the volume (Yuan et al., PLoS ONE 19(10) e0312339, 2024), fused with the
        light transmitted from the camera.
      </Documentation>
      <IntVectorProperty name="QualityPreset"
                            command="SetQualityPreset"
                            number_of_elements="1"
                            default_values="1">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Interactive" />
          <Entry value="1" text="Balanced" />
          <Entry value="2" text="High" />
        </EnumerationDomain>
        <Documentation>Quality preset: selecting one sets Number Of Lights, Field Resolution Scale, Field Precision, Ambient Interpolation and Sample Distance of the mapper to the preset's values (measured in docs/tradeoff.md); those properties set afterwards win. Balanced is the defaults. The panel's fields of those properties keep the values they show.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfLights"
                            command="SetNumberOfLights"
                            number_of_elements="1"
                            default_values="72">
        <IntRangeDomain name="range" min="1" max="4096" />
        <Documentation>Number of disc lights on the sphere around the volume (the paper's Eq 6; it uses 72). More lights give smoother, slower-to-compute ambient light. Recomputes the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="LightSet"
                            command="SetLightSet"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Antipodal" />
          <Entry value="1" text="Fibonacci" />
        </EnumerationDomain>
        <Documentation>Placement of the light directions: Antipodal (N/2 relaxed points plus their antipodes, so every hemisphere holds N/2) or the Fibonacci sphere. Recomputes the field.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="DiscRadiusScale"
                            command="SetDiscRadiusScale"
                            number_of_elements="1"
                            default_values="1.001" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0.01" max="4" />
        <Documentation>Disc radius relative to the radius of the volume's bounding sphere. Below 1 some lights leave the rim of the volume unlit (the paper's Figs 5 and 9). Recomputes the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="F0"
                            command="SetF0"
                            number_of_elements="1"
                            default_values="0">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Schlick reflectance at normal incidence for the reflected rays of the precompute; 0 skips the reflection pass. Recomputes the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Epsilon"
                            command="SetEpsilon"
                            number_of_elements="1"
                            default_values="0.001" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="1e-06" max="0.5" />
        <Documentation>Intensity below which a reflected ray stops. Recomputes the field when F0 &gt; 0.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SpawnEpsilon"
                            command="SetSpawnEpsilon"
                            number_of_elements="1"
                            default_values="0.01" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="1e-06" max="0.5" />
        <Documentation>Reflected intensity below which no secondary ray is spawned. Recomputes the field when F0 &gt; 0.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ReflectionGenerations"
                            command="SetReflectionGenerations"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="1" max="4" />
        <Documentation>Generations of reflected rays. Recomputes the field when F0 &gt; 0.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="FieldResolutionScale"
                            command="SetFieldResolutionScale"
                            number_of_elements="1"
                            default_values="0.5">
        <DoubleRangeDomain name="range" min="0.25" max="1" />
        <Documentation>Resolution of the ambient field relative to the grid of the paper's Eq 7 (isotropic cells of the in-plane pixel spacing): 1 (default), 0.5 or 0.25; other values snap to the nearest of these. 0.5 computes 4 to 6 times faster with 8 times less memory, at a visible loss at opaque surfaces (docs/tradeoff.md). Recomputes the field.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="FieldPrecision"
                            command="SetFieldPrecision"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Float32" />
          <Entry value="1" text="Float16" />
        </EnumerationDomain>
        <Documentation>Storage of the field: Float32, or Float16 for half the memory. Recomputes the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="FieldSampling"
                            command="SetFieldSampling"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Slab entry" />
          <Entry value="1" text="Entry-exit mean" />
          <Entry value="2" text="Cell centre" />
          <Entry value="3" text="Slab mean" />
          <Entry value="4" text="Visible depth" />
        </EnumerationDomain>
        <Documentation>What a field cell records of each light's path through it: the light entering the cell (too bright at opaque surfaces thinner than a field cell), the mean of the light entering and leaving it (what the viewer sees there), the light at the cell centre, averaged over the path, or weighted as a viewer along the sweep axis sees it. Recomputes the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="AmbientInterpolation"
                            command="SetAmbientInterpolation"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Inverse distance (Eq 13)" />
          <Entry value="1" text="Masked trilinear" />
          <Entry value="2" text="Trilinear" />
        </EnumerationDomain>
        <Documentation>Interpolation of the field at a ray sample: masked trilinear (trilinear over the non-zero neighbours, renormalised), the paper's inverse-distance weights (Eq 13), or plain trilinear (darkens surfaces; for comparison). Does not recompute the field.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Dim1"
                            command="SetDim1"
                            number_of_elements="1"
                            default_values="0.6">
        <DoubleRangeDomain name="range" min="0" max="8" />
        <Documentation>Weight of the ambient light in the fusion (Eq 15: Dim1 * ambient + Dim2 * transmitted). Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Dim2"
                            command="SetDim2"
                            number_of_elements="1"
                            default_values="0.4">
        <DoubleRangeDomain name="range" min="0" max="8" />
        <Documentation>Weight of the light transmitted from the camera in the fusion (Eq 15). Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="Exposure"
                            command="SetExposure"
                            number_of_elements="1"
                            default_values="1.5">
        <DoubleRangeDomain name="range" min="0" max="16" />
        <Documentation>Scale on the lit colour before it is composited over the background (opacity and background unchanged), to bring the fusion, whose opaque surfaces are about half as bright as plain DVR, back to a comparable brightness; Plain DVR is not scaled. Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="SampleDistance"
                            command="SetSampleDistance"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="1000" />
        <Documentation>Distance between samples along a ray, in dataset units; 0 chooses half the smallest in-plane spacing, at most a quarter of the volume's thinnest extent (so that a thin slab still gets samples). Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="EarlyTerminationThreshold"
                            command="SetEarlyTerminationThreshold"
                            number_of_elements="1"
                            default_values="0.996078431372549" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0.5" max="1" />
        <Documentation>Accumulated opacity at which a ray stops (VTK's default is 1 - 1/255). Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ShadingMode"
                            command="SetShadingMode"
                            number_of_elements="1"
                            default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Fusion" />
          <Entry value="1" text="Ambient only" />
          <Entry value="2" text="Transmitted only" />
          <Entry value="3" text="Plain DVR" />
        </EnumerationDomain>
        <Documentation>Fusion (Eq 15), the ambient term alone, the transmitted term alone (needs no field), or plain emission-absorption volume rendering as ParaView's Volume unshaded (needs no field). Does not recompute the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="KeyLights"
                            command="SetKeyLights"
                            number_of_elements="1"
                            default_values="0">
        <BooleanDomain name="bool" />
        <Documentation>Light the volume also with the view's lights (the Light Inspector's light kit, headlight and added lights), each with its colour and intensity and a shadow: a headlight's is free, every other light's is a transmittance volume on the field's grid, swept again only when its direction relative to the volume, the opacity or the data change (light-kit lights follow the camera, so they are swept on every camera move). With Shade on (the Volume representation's Lighting), they shade with Blinn-Phong on the scalar gradient and its Ambient, Diffuse, Specular and Specular Power. Does not recompute the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="TransmittedReading"
                            command="SetTransmittedReading"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Headlight (1 - A)" />
          <Entry value="1" text="Schlick" />
          <Entry value="2" text="Lambert" />
        </EnumerationDomain>
        <Documentation>The reading of the transmitted term Dim2 (1 - A) r: the paper's (r = 1), Schlick at F0 = 0 on the scalar gradient (r = 1 - g (1 - |n.v|)^5) or a Lambert headlight (r = |n.v|). Does not recompute the field.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="RenderBackend"
                            command="SetRenderBackend"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <EnumerationDomain name="enum">
          <Entry value="0" text="GPU" />
          <Entry value="1" text="CPU" />
        </EnumerationDomain>
        <Documentation>GPU: the fusion shader; CPU: the reference ray caster of the core, drawn as an image (slow; for comparison).</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfThreads"
                            command="SetNumberOfThreads"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="256" />
        <Documentation>Threads for the precompute and the CPU backend; 0 uses every core.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="MaxFieldError"
                            command="SetMaxFieldError"
                            number_of_elements="1"
                            default_values="0">
        <DoubleRangeDomain name="range" min="0" max="1" />
        <Documentation>Error budget: the largest relative error of the ambient field at the visible points to accept (0.01 = 1%). Above 0 it picks the cheapest Number Of Lights, Field Resolution Scale and Field Precision that the trade study's error model predicts to meet it for this volume and transfer function, in place of those properties and the quality preset (which keep their values and apply again at 0); with a warning when none is predicted to meet it (then the most accurate is used). 0 (default) turns it off. Recomputes the field.</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="MemoryLimitGiB"
                            command="SetMemoryLimitGiB"
                            number_of_elements="1"
                            default_values="0" panel_visibility="advanced">
        <DoubleRangeDomain name="range" min="0" max="16384" />
        <Documentation>Memory one field precompute may take, in GiB; 0 chooses min(8 GiB, half the memory available when it starts). A field that would need more is not computed and the error says how to fit (a lower Field Resolution Scale or a higher limit). Does not recompute the field.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="LightCutFaces"
                            command="SetLightCutFaces"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <IntRangeDomain name="range" min="0" max="1" />
        <Documentation>1: what the mapper's clipping planes and cropping remove is empty to the light too, so a cut face is lit as if the data beyond it were removed (a plane or crop change recomputes the field); 0: only the rays are cut.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="AsynchronousPrecompute"
                            command="SetAsynchronousPrecompute"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>Compute the ambient field on a worker thread in the GUI, so it stays usable during a precompute: the view redraws with the previous field until the new one arrives. pvpython, pvbatch and servers always compute before drawing. On by default here; off by default on vtkAmbientFieldVolumeMapper.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="ProgressiveRefinement"
                            command="SetProgressiveRefinement"
                            number_of_elements="1"
                            default_values="1" panel_visibility="advanced">
        <BooleanDomain name="bool" />
        <Documentation>With Asynchronous Precompute: after an opacity edit, a cut or new data, the view first shows a coarse field (fewer lights, a coarser grid, computed in a fraction of the time), then the requested field replaces it. A newer edit cancels both. The final image is the one without it. Does not recompute the field.</Documentation>
      </IntVectorProperty>

      <IntVectorProperty name="PrecomputeCount"
                         command="GetPrecomputeCount"
                         information_only="1">
        <SimpleIntInformationHelper />
        <Documentation>Read-only: how many field precomputes this representation has run.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="LastPrecomputeSeconds"
                            command="GetLastPrecomputeSeconds"
                            information_only="1">
        <SimpleDoubleInformationHelper />
        <Documentation>Read-only: wall time of the last field precompute, in seconds.</Documentation>
      </DoubleVectorProperty>
      <IdTypeVectorProperty name="FieldMemoryBytes"
                            command="GetFieldMemoryBytes"
                            information_only="1">
        <SimpleIdTypeInformationHelper />
        <Documentation>Read-only: bytes of the stored ambient field.</Documentation>
      </IdTypeVectorProperty>
    </RepresentationProxy>

    <Extension name="UniformGridRepresentation">
      <Documentation>
        Adds "Shadowless Volume" to the Representation menu of image data, next to Volume.
      </Documentation>
      <RepresentationType subproxy="ShadowlessVolumeRepresentation" text="Shadowless Volume" />
      <SubProxy>
        <Proxy name="ShadowlessVolumeRepresentation"
               proxygroup="representations"
               proxyname="ShadowlessVolumeRepresentation" />
        <!-- Colour map, opacity map, unit distance, coloured array, transform: the Volume
             representation's own properties, so ParaView's transfer-function editor drives
             this representation too. -->
        <ShareProperties subproxy="VolumeRepresentation">
          <Exception name="Input" />
          <Exception name="Visibility" />
          <Exception name="Representation" />
        </ShareProperties>
        <ExposedProperties>
          <PropertyGroup label="Shadowless (ambient field)">
          <Property name="QualityPreset" />
          <Property name="NumberOfLights" />
          <Property name="LightSet" />
          <Property name="DiscRadiusScale" />
          <Property name="F0" />
          <Property name="Epsilon" />
          <Property name="SpawnEpsilon" />
          <Property name="ReflectionGenerations" />
          <Property name="FieldResolutionScale" />
          <Property name="FieldPrecision" />
          <Property name="FieldSampling" />
          <Property name="AmbientInterpolation" />
          <Property name="Dim1" />
          <Property name="Dim2" />
          <Property name="Exposure" />
          <Property name="SampleDistance" />
          <Property name="EarlyTerminationThreshold" />
          <Property name="ShadingMode" />
          <Property name="KeyLights" />
          <Property name="TransmittedReading" />
          <Property name="RenderBackend" />
          <Property name="NumberOfThreads" />
          <Property name="MaxFieldError" />
          <Property name="MemoryLimitGiB" />
          <Property name="LightCutFaces" />
          <Property name="AsynchronousPrecompute" />
          <Property name="ProgressiveRefinement" />
            <Hints>
              <PropertyWidgetDecorator type="GenericDecorator"
                                       mode="visibility"
                                       property="Representation"
                                       value="Shadowless Volume" />
            </Hints>
          </PropertyGroup>
          <Property name="PrecomputeCount" />
          <Property name="LastPrecomputeSeconds" />
          <Property name="FieldMemoryBytes" />
        </ExposedProperties>
      </SubProxy>
    </Extension>
  </ProxyGroup>
</ServerManagerConfiguration>
