<!-- A normal-mapped rough metal rectangle (normals.png of the BSDF tests, tiled 3 × 3)
     standing in the plugin scenes' room, lit by one tilted area light from the upper left. -->
<scene version="3.0.0">
	<default name="normals" value="normals.png"/>
	<include filename="../plugins/room.xml"/>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="1.1" y="1.1"/>
			<rotate y="1" angle="20"/>
			<translate y="1.3" z="-0.5"/>
		</transform>
		<bsdf type="normalmap">
			<texture name="normalmap" type="bitmap">
				<string name="filename" value="../../../src/bsdfs/testdata/$normals"/>
				<boolean name="raw" value="true"/>
				<transform name="to_uv"><scale x="3" y="3"/></transform>
			</texture>
			<bsdf type="roughconductor">
				<string name="distribution" value="ggx"/>
				<float name="alpha" value="0.45"/>
			</bsdf>
		</bsdf>
	</shape>
	<shape type="rectangle">
		<transform name="to_world">
			<scale x="0.6" y="0.6"/>
			<lookat origin="-2.5, 3, 2" target="0, 1.2, 0" up="0, 1, 0"/>
		</transform>
		<emitter type="area"><rgb name="radiance" value="12, 11, 10"/></emitter>
	</shape>
</scene>
