<robot name="onshape">
  <link name="built">
    <visual>
      <origin xyz="0 0 0" rpy="0 -0 0" />
      <geometry>
        <mesh filename="package:///built.stl" />
      </geometry>
      <material name="built_material">
        <color rgba="0.61568627450980395466 0.81176470588235294379 0.92941176470588238168 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 -0 0" />
      <geometry>
        <mesh filename="package:///built.stl" />
      </geometry>
      <material name="built_material">
        <color rgba="0.61568627450980395466 0.81176470588235294379 0.92941176470588238168 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="0.0025468617416551020058 0.0011635861354306886728 0.050945931377309010279" rpy="0 0 0" />
      <mass value="0.019734783743356895669" />
      <inertia ixx="2.5334313647859483387e-06" ixy="-1.008683148705331033e-08" ixz="-6.2715512724062067677e-09" iyy="5.1213750372853994671e-07" iyz="-1.8807337049021747091e-07" izz="2.1096008261660700434e-06" />
    </inertial>
  </link>
  <link name="rod1">
    <visual>
      <origin xyz="0.010000000000000000208 0.049999999999999995837 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///rod1.stl" />
      </geometry>
      <material name="rod1_material">
        <color rgba="0.64705882352941179736 0.64705882352941179736 0.64705882352941179736 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="0.010000000000000000208 0.049999999999999995837 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///rod1.stl" />
      </geometry>
      <material name="rod1_material">
        <color rgba="0.64705882352941179736 0.64705882352941179736 0.64705882352941179736 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="-5.1653668203949834936e-18 0.020000000000000003886 -0.0012499999999999993755" rpy="0 0 0" />
      <mass value="0.0028399281198533575174" />
      <inertia ixx="4.4255120235770515852e-07" ixy="-3.4974805639592267277e-25" ixz="-3.0325424329074975697e-61" iyy="2.6939954416361096884e-08" iyz="4.4979680505552241579e-61" izz="4.6653289831588565132e-07" />
    </inertial>
  </link>
  <link name="connecting_rod1">
    <visual>
      <origin xyz="0.010000000000000000208 -0.0099999999999999915345 -0.0050000000000000001041" rpy="-1.570796326794896558 -1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///connecting_rod1.stl" />
      </geometry>
      <material name="connecting_rod1_material">
        <color rgba="0.2313725490196078538 0.38039215686274507888 0.7058823529411765163 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="0.010000000000000000208 -0.0099999999999999915345 -0.0050000000000000001041" rpy="-1.570796326794896558 -1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///connecting_rod1.stl" />
      </geometry>
      <material name="connecting_rod1_material">
        <color rgba="0.2313725490196078538 0.38039215686274507888 0.7058823529411765163 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="-1.0414108273109289001e-17 -0.029999999999999988481 -0.0012500000000000002429" rpy="0 0 0" />
      <mass value="0.0044599281198533617665" />
      <inertia ixx="1.6927190122843862784e-06" ixy="2.9177016294330392793e-24" ixz="-1.0986720744891404737e-61" iyy="4.1283704416361155428e-08" iyz="-1.1334821599929880029e-61" izz="1.7293569582425669941e-06" />
    </inertial>
  </link>
  <link name="effector">
    <visual>
      <origin xyz="0.010000000000000001943 -0.049999999999999995837 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///effector.stl" />
      </geometry>
      <material name="effector_material">
        <color rgba="0.91764705882352937127 0.91764705882352937127 0.91764705882352937127 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="0.010000000000000001943 -0.049999999999999995837 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///effector.stl" />
      </geometry>
      <material name="effector_material">
        <color rgba="0.91764705882352937127 0.91764705882352937127 0.91764705882352937127 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="-0.0061176267047183437164 0.0051037425419814611005 -0.0035514320862127012404" rpy="0 0 0" />
      <mass value="0.0038207811339355168476" />
      <inertia ixx="1.284867851507867062e-07" ixy="-1.0739167206929104823e-08" ixz="-2.4852517841812745228e-08" iyy="1.4413542768586404476e-07" iyz="-9.6724446180649743795e-09" izz="2.2497839921284313654e-07" />
    </inertial>
  </link>
  <link name="eff">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0" />
      <mass value="1e-9" />
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0" />
    </inertial>
  </link>
  <joint name="eff_frame" type="fixed">
    <origin xyz="-0.0050000000000000131145 0.012000000000000017597 -0.0025000000000000004857" rpy="-1.570796326794896558 1.570796326794896558 0" />
    <parent link="effector" />
    <child link="eff" />
    <axis xyz="0 0 0" />
  </joint>
  <link name="sphere">
    <inertial>
      <origin xyz="3.7737048144350271877e-77 2.1048616860345132382e-19 -4.8287440805241118513e-62" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="6.537123184578524541e-70" ixz="-1.3242451851846463438e-51" iyy="1.6362461737446855591e-11" iyz="-7.5073949781846991965e-54" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop3_B" type="revolute">
    <origin xyz="-0.0096592582628906940162 -0.0025881904510252004559 -0.0074999999999999997224" rpy="3.141592653589793116 3.469446951952502881e-16 -0.021170584225393276195" />
    <parent link="effector" />
    <child link="sphere" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <link name="sphere_2">
    <inertial>
      <origin xyz="-7.191467820726652806e-88 2.1048616860345132382e-19 4.8287440805241118513e-62" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="2.3157221214486965977e-80" ixz="9.7997586976775227966e-54" iyy="1.6362461737446855591e-11" iyz="7.5073949781846991965e-54" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop2_B" type="revolute">
    <origin xyz="-1.7347234759768070944e-18 6.9388939039072283776e-18 -0.0024999999999999996184" rpy="-3.141592653589793116 1.1122345866076180164e-28 3.1204220693644000306" />
    <parent link="effector" />
    <child link="sphere_2" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free2_rod1" type="revolute">
    <origin xyz="0 -0.059999999999999983902 0" rpy="-3.141592653589793116 7.0113230956924185612e-27 1.704204991525385563e-18" />
    <parent link="connecting_rod1" />
    <child link="effector" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" lower="-1.570796326794896558" upper="1.570796326794896558" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free1_rod1" type="revolute">
    <origin xyz="-1.7347234759768070944e-18 0.040000000000000007772 0" rpy="3.141592653589793116 -5.7397185098697670323e-42 -7.0922928823064416586e-19" />
    <parent link="rod1" />
    <child link="connecting_rod1" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="mot1_rod1" type="revolute">
    <origin xyz="0.0050000000000004901635 -0.0099999999999999776568 0.049999999999999863998" rpy="-1.570796326794896558 0.021170584225393279665 1.570796326794896558" />
    <parent link="built" />
    <child link="rod1" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <link name="rod2">
    <visual>
      <origin xyz="-0.010000000000000001943 0.050000000000000002776 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///rod2.stl" />
      </geometry>
      <material name="rod2_material">
        <color rgba="0.76862745098039220171 0.88627450980392152857 0.95294117647058818044 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="-0.010000000000000001943 0.050000000000000002776 0.0050000000000000001041" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///rod2.stl" />
      </geometry>
      <material name="rod2_material">
        <color rgba="0.76862745098039220171 0.88627450980392152857 0.95294117647058818044 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="-1.7347234759768070944e-18 0.020000000000000000416 -0.0012499999999999985081" rpy="0 0 0" />
      <mass value="0.0028399281198533622879" />
      <inertia ixx="4.4255120235770611144e-07" ixy="-2.4048893201030063611e-75" ixz="1.1691513868834346597e-48" iyy="2.6939954416361169676e-08" iyz="-4.3573723108501163123e-49" izz="4.6653289831588671011e-07" />
    </inertial>
  </link>
  <link name="connecting_rod2">
    <visual>
      <origin xyz="-0.0099999999999999967387 0.010000000000000001943 0.0074999999999999997224" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///connecting_rod2.stl" />
      </geometry>
      <material name="connecting_rod2_material">
        <color rgba="0.97254901960784312376 0.52941176470588235947 0.0039215686274509803377 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="-0.0099999999999999967387 0.010000000000000001943 0.0074999999999999997224" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///connecting_rod2.stl" />
      </geometry>
      <material name="connecting_rod2_material">
        <color rgba="0.97254901960784312376 0.52941176470588235947 0.0039215686274509803377 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="1.7347234759768070944e-18 0.030000000000000005829 -0.0012499999999999993755" rpy="0 0 0" />
      <mass value="0.0044599281198533661033" />
      <inertia ixx="1.69271901228439009e-06" ixy="0" ixz="-5.0733193910473366465e-96" iyy="4.128370441636120175e-08" iyz="0" izz="1.7293569582425710175e-06" />
    </inertial>
  </link>
  <link name="sphere_3">
    <inertial>
      <origin xyz="8.6736173798840354721e-19 2.1048616860345132382e-19 -3.7607431885337201965e-75" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="1.5752055544494257792e-28" ixz="-1.2118892112117079467e-67" iyy="1.6362461737446855591e-11" iyz="-3.9037783585703526353e-67" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop1_B" type="revolute">
    <origin xyz="0 0 -0.002499999999999998751" rpy="1.880473962268720761e-55 -4.0583476162763403791e-55 -1.9618098062391555736" />
    <parent link="connecting_rod2" />
    <child link="sphere_3" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <link name="sphere_4">
    <inertial>
      <origin xyz="0 2.1048616860345132382e-19 3.1205138925034140694e-109" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="0" ixz="0" iyy="1.6362461737446855591e-11" iyz="4.85155765873171496e-101" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop2_A" type="revolute">
    <origin xyz="5.2041704279304212832e-18 0.05999999999999999778 0" rpy="-3.141592653589793116 -0 1.570796326794896558" />
    <parent link="connecting_rod2" />
    <child link="sphere_4" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free1_rod2" type="revolute">
    <origin xyz="-5.2041704279304212832e-18 0.040000000000000000833 -0.0024999999999999996184" rpy="-2.5639079630131276433e-26 2.4799494635820430051e-26 1.6300352109594598639e-51" />
    <parent link="rod2" />
    <child link="connecting_rod2" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="mot1_rod2" type="revolute">
    <origin xyz="0.0050000000000000001041 0.010000000000000001943 0.050000000000000002776" rpy="-1.570796326794896558 2.7817834526774081734e-52 1.570796326794896558" />
    <parent link="built" />
    <child link="rod2" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <link name="transmission_rod">
    <visual>
      <origin xyz="-0.0651280255715052242 0.019879100117537122638 -0.012500000000000000694" rpy="-1.570796326794896558 -1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission_rod.stl" />
      </geometry>
      <material name="transmission_rod_material">
        <color rgba="0.61568627450980395466 0.81176470588235294379 0.92941176470588238168 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="-0.0651280255715052242 0.019879100117537122638 -0.012500000000000000694" rpy="-1.570796326794896558 -1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission_rod.stl" />
      </geometry>
      <material name="transmission_rod_material">
        <color rgba="0.61568627450980395466 0.81176470588235294379 0.92941176470588238168 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="2.8060535515204258973e-45 0.020000000000000017764 -0.0012500000000000011102" rpy="0 0 0" />
      <mass value="0.0014908241231472102797" />
      <inertia ixx="2.5455463060062695995e-07" ixy="-1.1018988326201712432e-50" ixz="1.2730619656138364113e-49" iyy="4.0274813417428050371e-09" iyz="-3.5165801348796990679e-49" izz="2.5702917014742473399e-07" />
    </inertial>
  </link>
  <link name="transmission">
    <visual>
      <origin xyz="-0.034976213514804843641 0.029106240063905719495 0.0074999999999999997224" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission.stl" />
      </geometry>
      <material name="transmission_material">
        <color rgba="0.49803921568627451677 0.49803921568627451677 0.49803921568627451677 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="-0.034976213514804843641 0.029106240063905719495 0.0074999999999999997224" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission.stl" />
      </geometry>
      <material name="transmission_material">
        <color rgba="0.49803921568627451677 0.49803921568627451677 0.49803921568627451677 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="-0.0030939854094637828097 0.0050566635971917087145 -0.0012500000000000011102" rpy="0 0 0" />
      <mass value="0.0013380381830738910607" />
      <inertia ixx="2.8702770933945239521e-08" ixy="1.2185031886212285378e-08" ixz="-2.2926862024493741429e-49" iyy="3.8998137300128704635e-08" iyz="8.1150332223737628012e-50" izz="6.6307118460038632448e-08" />
    </inertial>
  </link>
  <link name="transmission_connecting_rod">
    <visual>
      <origin xyz="-0.052865487330015635548 0.059088584270511820828 0.010000000000000001943" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission_connecting_rod.stl" />
      </geometry>
      <material name="transmission_connecting_rod_material">
        <color rgba="0.98039215686274505668 0.71372549019607844922 0.0039215686274509803377 1.0" />
      </material>
    </visual>
    <collision>
      <origin xyz="-0.052865487330015635548 0.059088584270511820828 0.010000000000000001943" rpy="1.570796326794896558 1.570796326794896558 0" />
      <geometry>
        <mesh filename="package:///transmission_connecting_rod.stl" />
      </geometry>
      <material name="transmission_connecting_rod_material">
        <color rgba="0.98039215686274505668 0.71372549019607844922 0.0039215686274509803377 1.0" />
      </material>
    </collision>
    <inertial>
      <origin xyz="1.3877787807814580015e-17 0.029999999999999991951 -0.0012499999999999976408" rpy="0 0 0" />
      <mass value="0.0021658241231472083639" />
      <inertia ixx="7.6108700467423121719e-07" ixy="3.2025754533587001792e-36" ixz="-7.3714439815004987136e-38" iyy="5.785293841742792343e-09" iyz="-6.5992487305414623267e-40" izz="7.6461623172102902745e-07" />
    </inertial>
  </link>
  <link name="sphere_5">
    <inertial>
      <origin xyz="8.9248816351849286269e-49 2.1048616860345132382e-19 -1.7347234759768070944e-18" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="-3.8476253879788674918e-51" ixz="-1.5775803502833761265e-42" iyy="1.6362461737446855591e-11" iyz="1.5429105509807297905e-43" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop3_A" type="revolute">
    <origin xyz="6.0715321659188248304e-18 0.05999999999999999778 1.7347234759768070944e-18" rpy="-3.141592653589793116 -1.6250533601386852917e-33 -3.141592653589793116" />
    <parent link="transmission_connecting_rod" />
    <child link="sphere_5" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free3_rod3" type="revolute">
    <origin xyz="-0.0099999999999999915345 0.0080000000000000105749 -0.002499999999999998751" rpy="1.8201011498345231359e-16 -6.013629783791155957e-16 -1.5707963267949633934" />
    <parent link="transmission" />
    <child link="transmission_connecting_rod" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <link name="sphere_6">
    <inertial>
      <origin xyz="-8.6736173798840354721e-19 -3.2589607833501629372e-18 1.7347234759768070944e-18" rpy="0 0 0" />
      <mass value="6.5449846949787395569e-06" />
      <inertia ixx="1.6362461737446855591e-11" ixy="1.8339674080956790613e-54" ixz="-3.2496870407711216637e-43" iyy="1.6362461737446855591e-11" iyz="1.9256498475813516899e-56" izz="1.6362461737446855591e-11" />
    </inertial>
  </link>
  <joint name="closedloop1_A" type="revolute">
    <origin xyz="1.7347234759768070944e-17 0.008000000000000003636 0" rpy="5.1342448982226077446e-17 2.2017968259951186298e-16 -1.5707963267949633934" />
    <parent link="transmission" />
    <child link="sphere_6" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free2_rod3" type="revolute">
    <origin xyz="-3.4694469519536141888e-18 0.040000000000000007772 -0.0025000000000000013531" rpy="-5.0342327325063659791e-26 7.3518619293218564457e-26 1.5707963267949036634" />
    <parent link="transmission_rod" />
    <child link="transmission" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
  <joint name="free1_rod3" type="revolute">
    <origin xyz="0.0075000000000001766642 0.012070552360820205329 0.057727406610312198554" rpy="-1.570796326794896558 3.5527136788004875187e-15 1.570796326794896558" />
    <parent link="built" />
    <child link="transmission_rod" />
    <axis xyz="0 0 1" />
    <limit effort="1" velocity="20" />
    <joint_properties friction="0.0" />
  </joint>
</robot>
